# plant mass x 0.8, controller nominal
name: odin-t1-mass-0.8
group: mismatch
task: depth-attitude
vehicle: odin
model_scale: {mass: 0.8}
