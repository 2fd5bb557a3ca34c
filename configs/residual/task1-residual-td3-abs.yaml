# Residual TD3 on task 1, the best task-1 reading measured (results/residual/README.md,
# task1-norm-abs-burnin-100): the preset task1-residual-td3.yaml with the reward's errors priced
# as Lambda . abs(e) (tracking_error: absolute, not the paper's square, which makes cm and mrad
# errors nearly free), F normalised in the reward, 6000 env steps of critic-only burn-in, 100
# episodes. 5 seeds: held-out scores 0.62-0.82 of the paper PID's error on every seed, the
# robustness suite's IQM 0.88 [0.86, 0.90]; from the paper's start 3 of 5 seeds at or below the
# PID on all three task-1 scenarios.
env:
  task: task1
  scenario: random
  max_steps: 600
  task_params:
    thrust_unit: normalised
    tracking_error: absolute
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
  actor_burn_in_steps: 6000  # then 10 episodes of critic-only updates, the actor still the PID
train:
  episodes: 100
  seed: 0
  checkpoint_every: 10
  validate_every: 5  # score against the PID on 8 validation episodes; export the best (docs/learning.md)
