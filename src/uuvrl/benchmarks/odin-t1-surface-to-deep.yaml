# from the surface down to 8 m
name: odin-t1-surface-to-deep
group: nominal
task: depth-attitude
vehicle: odin
initial_state: [0, 0, 0, 0, 0, 0]
target: [8, 0, 0]
