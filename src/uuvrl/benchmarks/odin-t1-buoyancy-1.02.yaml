# plant buoyancy (B = 1224 N: 24 N net) x 1.02, controller nominal
name: odin-t1-buoyancy-1.02
group: mismatch
task: depth-attitude
vehicle: odin
model_scale: {buoyancy: 1.02}
