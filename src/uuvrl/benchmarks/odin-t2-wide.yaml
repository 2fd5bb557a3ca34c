# a reference of 3 m amplitude about 4 m, clipped to [1.5, 6.5] m
name: odin-t2-wide
group: nominal
task: depth-tracking
vehicle: odin
reference:
  ref_amplitude_m: 3.0
  ref_mean_m: 4.0
  ref_clip_m: [1.5, 6.5]
