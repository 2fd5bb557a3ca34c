# plant damping x 1.2, controller nominal
name: odin-t1-damping-1.2
group: mismatch
task: depth-attitude
vehicle: odin
model_scale: {damping: 1.2}
