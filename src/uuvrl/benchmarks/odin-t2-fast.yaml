# the reference three times as fast
name: odin-t2-fast
group: nominal
task: depth-tracking
vehicle: odin
reference: {ref_time_scale_s: 10.0}
