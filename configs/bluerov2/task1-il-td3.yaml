# BlueROV2 Heavy, task 1 (depth and attitude), the paper-faithful IL-TD3 of section 6: the paper's
# hyper-parameters (configs/paper/task1-il-td3.yaml) with the paper's PID as the expert in the
# reading that settles on this vehicle (newton; the normalized reading limit-cycles in roll and
# pitch, docs/deploy.md), at 20 Hz (`uuvrl deploy --rate 20`) and the T200 limit at 16 V. The
# sim-to-real conditions are those of task1-residual-td3.yaml but for its lag and model margins
# (here 20-60 ms and +/-20 %, the expected ranges; docs/deploy.md, "Training for the
# real vehicle"). Not trained here yet (400 episodes at 4 updates per step).
env:
  id: uuvrl/BlueROV2DepthAttitude-v0
  task: task1
  scenario: random
  dt: 0.05
  max_steps: 600  # 30 s
  obs_noise_std: [0.005, 0.003, 0.003, 0.02, 0.01, 0.01]
  domain:
    thruster_lag_s: [0.02, 0.06]
    battery_volts: [13.5, 16.8]
    control_delay_steps: [0, 1]
    sensor_bias: [0.02, 0.01, 0.01, 0.0, 0.0, 0.0]
    model_spread: {mass: 0.2, added_mass: 0.2, damping: 0.2, buoyancy: 0.2}
    current_probability: 0.5
    current_scale: [0.0, 0.5]
algo:
  name: il-td3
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
  updates_per_step: 4
  m_min: 60000
  bc_batch_size: 64
  bc_iterations: 10
  bc_lr: 0.001
  bc_l2_coef: 0.0001
train:
  episodes: 400
  seed: 0
  expert: paper  # the paper's PID, newton reading on this vehicle
  checkpoint_every: 10
  validate_every: 10
  validation_domain:
    thruster_lag_s: [0.02, 0.06]
    battery_volts: [13.5, 16.8]
    control_delay_steps: [0, 1]
    sensor_bias: [0.02, 0.01, 0.01, 0.0, 0.0, 0.0]
    model_spread: {mass: 0.2, added_mass: 0.2, damping: 0.2, buoyancy: 0.2}
    current_probability: 0.5
    current_scale: [0.0, 0.5]
