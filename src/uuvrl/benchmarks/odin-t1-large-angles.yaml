# large initial roll and pitch (1.3 rad)
name: odin-t1-large-angles
group: nominal
task: depth-attitude
vehicle: odin
initial_state: [3, 1.3, 1.3, 0, 0, 0]
target: [3, 0, 0]
