# thruster 2 dies at 20 s
name: odin-t1-fault-t2-dead-mid
group: faults
task: depth-attitude
vehicle: odin
faults: ['2:dead@20']
