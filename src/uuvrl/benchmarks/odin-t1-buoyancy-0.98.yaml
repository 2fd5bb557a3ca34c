# plant buoyancy (B = 1224 N: 24 N net) x 0.98, controller nominal
name: odin-t1-buoyancy-0.98
group: mismatch
task: depth-attitude
vehicle: odin
model_scale: {buoyancy: 0.98}
