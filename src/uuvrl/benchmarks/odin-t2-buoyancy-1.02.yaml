# plant buoyancy x 1.02 (24 N net up)
name: odin-t2-buoyancy-1.02
group: mismatch
task: depth-tracking
vehicle: odin
model_scale: {buoyancy: 1.02}
