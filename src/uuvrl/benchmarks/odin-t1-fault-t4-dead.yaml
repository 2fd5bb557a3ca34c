# thruster 4 dead
name: odin-t1-fault-t4-dead
group: faults
task: depth-attitude
vehicle: odin
faults: ['4:dead']
