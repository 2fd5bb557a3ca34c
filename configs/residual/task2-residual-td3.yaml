# Residual TD3 on task 2 (depth trajectory tracking, random starts and reference phase,
# dt 0.5 s): TD3 learns a correction within +/- 0.3 (normalised action, 18 N) added to the
# paper's PID, action = clip(PID + 0.3 * actor, -1, 1); the actor's output layer starts at zero,
# so the untrained controller is the PID (uuvrl.learning.residual, docs/learning.md).
# Noise (exploration, target smoothing) is in the actor's units: 0.1 is 0.03 of action.
env:
  task: task2
  scenario: random
  max_steps: 600
algo:
  name: residual-td3
  residual_scale: 0.3
  gamma: 0.99
  tau: 0.005
  actor_lr: 0.001
  critic_lr: 0.001
  batch_size: 256
  buffer_size: 120000
  exploration_noise: 0.1
  policy_noise: 0.2
  noise_clip: 0.5
  policy_delay: 2
  updates_per_step: 1
  warmup_steps: 100  # the PID plus a uniform correction in +/- 0.3, no updates
train:
  episodes: 60
  seed: 0
  checkpoint_every: 10
  validate_every: 5  # score against the PID on 8 validation episodes; export the best (docs/learning.md)
