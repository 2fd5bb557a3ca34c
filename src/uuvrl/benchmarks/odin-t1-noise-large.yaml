# sensor noise 10 cm, 0.05 rad, 0.1 m/s, 0.05 rad/s
name: odin-t1-noise-large
group: sensing
task: depth-attitude
vehicle: odin
obs_noise_std: [0.1, 0.05, 0.05, 0.1, 0.05, 0.05]
