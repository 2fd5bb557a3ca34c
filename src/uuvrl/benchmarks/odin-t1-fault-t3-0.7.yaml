# thruster 3 at 70 % from the start
name: odin-t1-fault-t3-0.7
group: faults
task: depth-attitude
vehicle: odin
faults: ['3:0.7']
