# starts sinking and rolling
name: odin-t1-moving-start
group: nominal
task: depth-attitude
vehicle: odin
initial_state: [2, 0.2, -0.2, 0.5, 0.3, -0.3]
target: [4, 0, 0]
