# plant damping x 0.8, controller nominal
name: odin-t2-damping-0.8
group: mismatch
task: depth-tracking
vehicle: odin
model_scale: {damping: 0.8}
