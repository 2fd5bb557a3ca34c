# BlueROV2 Heavy, task 1 (depth and attitude), the recommended learner family (residual TD3) on
# the PID tuned on this vehicle's model (pid-tuned, newton reading; docs/baselines.md): a
# correction within +/-0.1 of the action range, gated to 0 at the set-point (the base decides
# where the vehicle settles). Measured (results/tank-test): the best validated actors of seeds
# 0-4 meet the tank-test bars on the twin in all 25 flights, as the tuned PID does (one seed's
# best is its untrained base), those of seeds 5-9 in 22 of 25 (misses by <= 4 mrad); on the twin
# they are level with the PID (the gain is in the transients that validation scores, 1-9 %). The reward is that of the
# ODIN preset task1-residual-td3-abs.yaml (errors priced as Lambda . abs(e), F normalised), at
# 20 Hz (fly it with `uuvrl deploy --rate 20`: at 10 Hz the tuned PID's roll and pitch loops
# oscillate once the thrusters lag) and the T200 limit at 16 V (39.9 N per vertical thruster).
# Sim-to-real conditions are on (docs/deploy.md, "Training for the real vehicle"): every episode
# draws its thruster lag (20-90 ms), battery voltage, control delay, sensor bias, model (+/-30 %)
# and, in half the episodes, a current; the observation carries sensor noise. The lag and model
# ranges are wider than what docs/deploy.md expects of the vehicle (up to 60 ms, +/-20 %), so that
# the expected worst case lies inside the training range, not on its edge.
env:
  id: uuvrl/BlueROV2DepthAttitude-v0
  task: task1
  scenario: random
  dt: 0.05
  max_steps: 600  # 30 s
  task_params:
    thrust_unit: normalised
    tracking_error: absolute
  obs_noise_std: [0.005, 0.003, 0.003, 0.02, 0.01, 0.01]  # z m, phi, theta rad, w m/s, p, q rad/s
  domain:
    thruster_lag_s: [0.02, 0.09]        # T200 spin-up time constant (docs/deploy.md), with margin
    battery_volts: [13.5, 16.8]         # 4S pack, low-voltage cut-off to full
    control_delay_steps: [0, 1]         # telemetry age + one MAVLink hop: 0-50 ms
    sensor_bias: [0.02, 0.01, 0.01, 0.0, 0.0, 0.0]  # depth zero (2 mbar), AHRS level error
    model_spread: {mass: 0.3, added_mass: 0.3, damping: 0.3, buoyancy: 0.3}
    current_probability: 0.5
    current_scale: [0.0, 0.5]           # of ODIN's paper profile: up to 15 N on Z, 7.5 N m on K, M
algo:
  name: residual-td3
  residual_base: pid-tuned
  residual_scale: 0.1
  residual_gate: [0.1, 0.05, 0.05, 0.2, 0.2, 0.2]  # z_err m, phi_err, theta_err rad, w m/s, p, q rad/s
  gamma: 0.99
  tau: 0.005
  actor_lr: 0.001
  critic_lr: 0.001
  batch_size: 256
  buffer_size: 200000
  exploration_noise: 0.05
  policy_noise: 0.2
  noise_clip: 0.5
  policy_delay: 2
  updates_per_step: 1
  warmup_steps: 100
  actor_burn_in_steps: 6000  # 10 episodes of critic-only updates, the actor still the base
train:
  episodes: 40
  seed: 0
  checkpoint_every: 10
  validate_every: 5
  validation_domain:  # validation draws the same sim-to-real conditions (never the flights' worlds)
    thruster_lag_s: [0.02, 0.09]
    battery_volts: [13.5, 16.8]
    control_delay_steps: [0, 1]
    sensor_bias: [0.02, 0.01, 0.01, 0.0, 0.0, 0.0]
    model_spread: {mass: 0.3, added_mass: 0.3, damping: 0.3, buoyancy: 0.3}
    current_probability: 0.5
    current_scale: [0.0, 0.5]
