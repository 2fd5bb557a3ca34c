# from 6 m up to 1 m, level
name: rov-t1-deep-to-shallow
group: nominal
task: depth-attitude
vehicle: bluerov2-heavy
initial_state: [6, 0, 0, 0, 0, 0]
target: [1, 0, 0]
