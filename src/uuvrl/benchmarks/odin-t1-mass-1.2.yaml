# plant mass x 1.2, controller nominal
name: odin-t1-mass-1.2
group: mismatch
task: depth-attitude
vehicle: odin
model_scale: {mass: 1.2}
