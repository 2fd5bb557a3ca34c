# Residual TD3 on task 2 (depth trajectory tracking, random starts and reference phase,
# dt 0.5 s): TD3 learns a correction within +/- 0.3 (normalised action, 18 N) added to the
# paper's PID, action = clip(PID + 0.3 * actor, -1, 1); the actor's output layer starts at zero,
# so the untrained controller is the PID (uuvrl.learning.residual, docs/learning.md).
# Noise (exploration, target smoothing) is in the actor's units: 0.05 is 0.015 of action.
# A quiet handover: 3000 env steps (5 episodes) of critic-only burn-in, exploration 0.05, 100
# episodes (results/residual/README.md, task2-burnin-quiet-100, 5 seeds): every seed within every
# task-2 bar of issue 17 (depth under the current 0.15-0.23x the PID's, normal -55..-81 %, fault
# -51..-82 %), its first 20 acting episodes within 10 % of the PID's reward per step on every
# seed (0.88-1.05), held-out scores 0.25-0.32 of the PID's error; 5-144 % more thrust than the
# PID, whose task-2 thrust is small (3.7-19.6 N).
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
  exploration_noise: 0.05
  policy_noise: 0.2
  noise_clip: 0.5
  policy_delay: 2
  updates_per_step: 1
  warmup_steps: 100  # the PID plus a uniform correction in +/- 0.3, no updates
  actor_burn_in_steps: 3000  # then 5 episodes of critic-only updates, the actor still the PID
train:
  episodes: 100
  seed: 0
  checkpoint_every: 10
  validate_every: 5  # score against the PID on 8 validation episodes; export the best (docs/learning.md)
