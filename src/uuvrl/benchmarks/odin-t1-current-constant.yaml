# a constant water velocity 0.2 m/s north, 0.1 m/s down
name: odin-t1-current-constant
group: currents
task: depth-attitude
vehicle: odin
current: constant
current_params:
  velocity_ned: [0.2, 0, 0.1]
