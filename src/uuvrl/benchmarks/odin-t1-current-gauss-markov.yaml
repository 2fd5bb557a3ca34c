# a Gauss-Markov current (0.1 m/s std per axis)
name: odin-t1-current-gauss-markov
group: currents
task: depth-attitude
vehicle: odin
current: gauss-markov
current_params:
  sigma: [0.1, 0.1, 0.1]
  tau_c: 20.0
