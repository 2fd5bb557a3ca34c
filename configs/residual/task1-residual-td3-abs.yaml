# Residual TD3 on task 1, the best task-1 reading measured (results/residual/README.md): the preset
# task1-residual-td3.yaml with the reward's errors priced as Lambda . abs(e) (tracking_error:
# absolute, not the paper's square, which makes cm and mrad errors nearly free), F normalised in
# the reward, 6000 env steps of critic-only burn-in, 220 episodes, and validation on 16 episodes of
# which 30 % start in the far region (the paper's kind of start: roll and pitch +-1 rad and a
# 4.8 m descent lie there). 5 seeds (task1-abs-far16-220): every seed ahead of the paper PID's
# depth error on all three task-1 scenarios from the paper's start (-31..-77 %), 3 of 5 within
# every bar of issue 17 (seeds 0 and 3 reach -49 % and -41 % of the PID under the current, the
# bar is -50 %); held-out scores 0.24-0.49 of the PID's error, robustness suite IQM 0.61
# [0.59, 0.62], every seed ahead (0.48-0.76). Seeds 5-7: 2 of 3 within every bar, seed 7 +20 %
# of the PID under the fault.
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
  episodes: 220
  seed: 0
  checkpoint_every: 10
  validate_every: 5  # score against the PID on the validation episodes; export the best (docs/learning.md)
  validation_episodes: 16
  validation_far_start_probability: 0.3
