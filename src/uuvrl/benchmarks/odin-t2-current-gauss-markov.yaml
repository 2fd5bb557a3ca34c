# a Gauss-Markov current (0.1 m/s std per axis)
name: odin-t2-current-gauss-markov
group: currents
task: depth-tracking
vehicle: odin
current: gauss-markov
current_params:
  sigma: [0.1, 0.1, 0.1]
