# vertical thruster 7 dies at 20 s
name: rov-t1-fault-t7-dead-mid
group: faults
task: depth-attitude
vehicle: bluerov2-heavy
faults: ['7:dead@20']
