# eq. 28 a quarter period later
name: odin-t1-current-phase
group: currents
task: depth-attitude
vehicle: odin
current: paper-task1
current_params: {phase: 1.5707963267948966}
