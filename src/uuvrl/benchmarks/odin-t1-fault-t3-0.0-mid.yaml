# thruster 3 at 0 % from 30 s
name: odin-t1-fault-t3-0.0-mid
group: faults
task: depth-attitude
vehicle: odin
faults: ['3:0.0@30']
