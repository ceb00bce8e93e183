run: generalist_state
seed: 0
device: cpu
threads: 1
num_envs: 1024
rollout_steps: 100
total_env_steps: 100000000
checkpoint_every: 25
keep_checkpoints: 3
log_every_s: 10.0
env:
  sim:
    quad: uzh_racing
    control_dt: 0.02
    max_substep: 0.0025
    randomization:
      mass: 0.0
      inertia: 0.0
      thrust: 0.0
      drag: 0.0
    gate:
      frame_width: 0.25
      frame_depth: 0.1
    compile: true
  reward:
    progress: 1.0
    gate_pass: 1.0
    crash: -4.0
    body_rate: -0.001
    diff_thrust: -0.0001
    diff_xy: -0.0002
    diff_z: -0.0002
    linear: 0.01
    lowpass_hz: 6.0
  max_steps: 1500
  start_jitter:
  - 0.8
  - 0.8
  - 0.6
  random_start_gate: 0.5
  max_gates: 10
ppo:
  gamma: 0.99
  gae_lambda: 0.95
  clip: 0.2
  epochs: 5
  minibatch: 16384
  value_coef: 0.5
  entropy_coef: 0.0
  max_grad_norm: 1.0
  lr: 0.0003
  lr_schedule: adaptive
  lr_min: 1.0e-05
  lr_max: 0.001
  kl_target: 0.01
  weight_decay: 1.0e-05
  normalize_advantages: true
  network:
    actor_hidden:
    - 128
    - 128
    critic_hidden:
    - 128
    - 128
    activation: tanh
    init_std: 0.5
    min_std: 0.0
tasks:
  tracks: []
  generator: spline
  generator_config: ''
  pool_size: 128
  seed: 0
  testset_seed: 0
  switching:
    rule: kalman
    min_length: 100
    seed: 0
    spearman:
      window: 600
      alpha: 1000.0
    kalman:
      sigma_level: 0.01
      sigma_trend: 0.0003
      sigma_obs: 1.0
      dt: 1.0
      epsilon: 0.01
      normalize: true
      scale_horizon: 100
      scale_warmup: 10
      prior_var: 1000000.0
    random:
      p: 0.0015
cluster:
  router: tcp/127.0.0.1:7447
  zenoh_config: ''
  workers: 0
  envs_per_worker: 0
  max_policy_lag: 0
  batch_steps: 0
  batch_timeout_s: 60.0
  weights_timeout_s: 60.0
  lease_ms: 5000
  max_message_mb: 512.0
  rollout_queue_mb: 4096.0
  task_state_every_s: 30.0
  liveliness_grace_s: 5.0
  status_every_s: 0.5
  warn_every_s: 10.0
