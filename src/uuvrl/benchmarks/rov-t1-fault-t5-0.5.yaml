# vertical thruster 5 at 50 %
name: rov-t1-fault-t5-0.5
group: faults
task: depth-attitude
vehicle: bluerov2-heavy
faults: ['5:0.5']
