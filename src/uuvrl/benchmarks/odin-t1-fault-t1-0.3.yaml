# thruster 1 at 30 % from the start
name: odin-t1-fault-t1-0.3
group: faults
task: depth-attitude
vehicle: odin
faults: ['1:0.3']
