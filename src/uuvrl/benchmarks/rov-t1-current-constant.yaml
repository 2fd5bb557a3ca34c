# a constant water velocity 0.2 m/s north, 0.1 m/s down
name: rov-t1-current-constant
group: currents
task: depth-attitude
vehicle: bluerov2-heavy
current: constant
current_params:
  velocity_ned: [0.2, 0, 0.1]
