# pitch reads 0.05 rad high
name: odin-t1-bias-pitch
group: sensing
task: depth-attitude
vehicle: odin
sensor_bias: [0, 0, 0.05, 0, 0, 0]
