# plant damping x 0.8, controller nominal
name: odin-t1-damping-0.8
group: mismatch
task: depth-attitude
vehicle: odin
model_scale: {damping: 0.8}
