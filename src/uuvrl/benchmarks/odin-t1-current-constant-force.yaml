# a constant 25 N downward force and 5 N m roll moment
name: odin-t1-current-constant-force
group: currents
task: depth-attitude
vehicle: odin
current: constant-force
current_params:
  value: [25, 5, 0]
