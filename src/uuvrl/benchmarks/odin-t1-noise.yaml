# sensor noise 2 cm, 0.01 rad, 0.02 m/s, 0.01 rad/s
name: odin-t1-noise
group: sensing
task: depth-attitude
vehicle: odin
obs_noise_std: [0.02, 0.01, 0.01, 0.02, 0.01, 0.01]
