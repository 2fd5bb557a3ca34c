# a fast sine (period 12.6 s) on Z, K, M
name: odin-t1-current-fast
group: currents
task: depth-attitude
vehicle: odin
current: sinusoidal
current_params:
  amplitude: [20, 10, 10]
  omega: 0.5
