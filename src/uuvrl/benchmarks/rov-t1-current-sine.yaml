# a sine of 15 N on Z and 3 N m on K, M (period 100 s)
name: rov-t1-current-sine
group: currents
task: depth-attitude
vehicle: bluerov2-heavy
current: sinusoidal
current_params:
  amplitude: [15, 3, 3]
  channels: [2, 3, 4]
