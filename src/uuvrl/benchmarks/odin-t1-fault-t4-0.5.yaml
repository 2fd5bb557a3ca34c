# thruster 4 at 50 % (the paper's fault)
name: odin-t1-fault-t4-0.5
group: faults
task: depth-attitude
vehicle: odin
faults: ['4:0.5']
