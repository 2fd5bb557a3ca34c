# depth sensor reads 0.1 m too deep
name: odin-t1-bias-depth
group: sensing
task: depth-attitude
vehicle: odin
sensor_bias: [0.1, 0, 0, 0, 0, 0]
