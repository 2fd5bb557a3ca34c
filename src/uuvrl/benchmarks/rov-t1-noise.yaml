# sensor noise 2 cm, 0.01 rad, 0.02 m/s, 0.01 rad/s
name: rov-t1-noise
group: sensing
task: depth-attitude
vehicle: bluerov2-heavy
obs_noise_std: [0.02, 0.01, 0.01, 0.02, 0.01, 0.01]
