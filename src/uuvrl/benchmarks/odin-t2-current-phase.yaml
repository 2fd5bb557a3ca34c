# the paper's current a quarter period later
name: odin-t2-current-phase
group: currents
task: depth-tracking
vehicle: odin
current: paper-task2
current_params: {phase: 1.5707963267948966}
