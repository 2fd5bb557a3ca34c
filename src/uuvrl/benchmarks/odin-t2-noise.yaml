# sensor noise 5 cm on depth, 0.05 m/s on heave
name: odin-t2-noise
group: sensing
task: depth-tracking
vehicle: odin
obs_noise_std: [0.05, 0.05, 0.01, 0.01, 0.01, 0.01]
