# plant mass x 1.2, controller nominal
name: rov-t1-mass-1.2
group: mismatch
task: depth-attitude
vehicle: bluerov2-heavy
model_scale: {mass: 1.2}
