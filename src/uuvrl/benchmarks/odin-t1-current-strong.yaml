# eq. 28 at 1.5 times its amplitude
name: odin-t1-current-strong
group: currents
task: depth-attitude
vehicle: odin
current: paper-task1
current_params:
  amplitude: [45, 22.5, 22.5]
