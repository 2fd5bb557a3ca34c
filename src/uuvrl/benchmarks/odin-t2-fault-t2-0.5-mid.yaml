# thruster 2 at 50 % from 100 s
name: odin-t2-fault-t2-0.5-mid
group: faults
task: depth-tracking
vehicle: odin
faults: ['2:0.5@100']
