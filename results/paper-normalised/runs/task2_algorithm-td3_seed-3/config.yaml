env:
  task: task2
  id: null
  scenario: random
  current: null
  faults: []
  observation: null
  dt: null
  max_steps: 600
  early_termination: null
  task_params:
    thrust_unit: normalised
  domain: {}
  model_scale: {}
  runaway: null
  obs_noise_std:
  - 0.0
algo:
  name: td3
  actor_hidden:
  - 300
  - 200
  - 100
  critic_hidden:
  - 400
  - 300
  - 200
  gamma: 0.99
  tau: 0.005
  actor_lr: 0.001
  critic_lr: 0.001
  batch_size: 100
  buffer_size: 120000
  exploration_noise: 0.1
  policy_noise: 0.3
  noise_clip: 0.5
  policy_delay: 2
  twin_critics: true
  target_smoothing: true
  updates_per_step: 1
  m_min: 60000
  critic_warmup_updates: 0
  warmup_steps: 6000
  actor_burn_in_steps: 0
  bc_batch_size: 64
  bc_iterations: 10
  bc_lr: 0.001
  bc_l2_coef: 0.0001
  bc_alpha: 2.5
  bc_weight: 1.0
  bc_anneal_episodes: 0
  q_filter: false
  residual_scale: 0.3
  residual_gate: null
  residual_base: pid
train:
  episodes: 200
  seed: 3
  expert: paper
  checkpoint_every: 10
  validate_every: 0
  validation_episodes: 8
  validation_seed: 7777
  validation_domain: {}
  validation_far_start_probability: 0.0
  keep_validated_actors: false
  torch_threads: 1
  sim_threads: 1
  n_seeds: 1
  tensorboard: true
  progress_bar: false
speed:
  fused_adam: true
  fast_update: true
  compile: null
  compile_cpp_wrapper: true
  compile_whole_update: null
  act_in_update: true
  matmul_dtype: auto
  flush_denormal: true
  keep_freed_memory: true
