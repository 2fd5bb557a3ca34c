# thruster 1 stuck at 10 N from 15 s
name: odin-t1-fault-t1-stuck-mid
group: faults
task: depth-attitude
vehicle: odin
faults: ['1:stuck=10@15']
