# plant buoyancy x 1.1 (about 11 N net up)
name: rov-t1-buoyancy-1.1
group: mismatch
task: depth-attitude
vehicle: bluerov2-heavy
model_scale: {buoyancy: 1.1}
