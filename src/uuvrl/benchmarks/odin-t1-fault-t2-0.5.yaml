# thruster 2 at 50 % from the start
name: odin-t1-fault-t2-0.5
group: faults
task: depth-attitude
vehicle: odin
faults: ['2:0.5']
