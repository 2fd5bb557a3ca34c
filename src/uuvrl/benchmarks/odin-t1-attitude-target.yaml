# hold a tilted attitude at 3 m
name: odin-t1-attitude-target
group: nominal
task: depth-attitude
vehicle: odin
initial_state: [3, 0, 0, 0, 0, 0]
target: [3, 0.3, -0.3]
