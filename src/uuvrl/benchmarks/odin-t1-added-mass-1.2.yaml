# plant added mass x 1.2, controller nominal
name: odin-t1-added-mass-1.2
group: mismatch
task: depth-attitude
vehicle: odin
model_scale: {added_mass: 1.2}
