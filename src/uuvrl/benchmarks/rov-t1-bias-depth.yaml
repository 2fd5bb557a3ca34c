# depth sensor reads 0.1 m too deep
name: rov-t1-bias-depth
group: sensing
task: depth-attitude
vehicle: bluerov2-heavy
sensor_bias: [0.1, 0, 0, 0, 0, 0]
