# plant added mass x 0.8, controller nominal
name: odin-t1-added-mass-0.8
group: mismatch
task: depth-attitude
vehicle: odin
model_scale: {added_mass: 0.8}
