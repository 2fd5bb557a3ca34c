# thruster 4 dead (the paper's fault)
name: odin-t2-fault-t4-dead
group: faults
task: depth-tracking
vehicle: odin
faults: ['4:dead']
