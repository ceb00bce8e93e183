run: st_kolibri_opening_ft2
seed: 0
device: cpu
threads: 1
num_envs: 1024
rollout_steps: 100
total_env_steps: 40000000
checkpoint_every: 25
keep_checkpoints: 3
snapshot_every: 10000000
init_from: runs/st_kolibri_opening_ft_std02/checkpoints/latest.pt
init_from_std: 0.2
critic_warmup: 0
log_every_s: 10.0
tensorboard: true
env:
  sim:
    quad: kolibri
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
      clearance: 0.0
    compile: true
  reward:
    kind: state
    progress: 1.0
    progress_to: opening
    gate_pass: 0.0
    error: 0.0
    crash: -4.0
    body_rate: -0.001
    diff_thrust: -0.0001
    diff_xy: -0.0002
    diff_z: -0.0002
    linear: 0.01
    view: 0.0
    lowpass_hz: 6.0
  max_steps: 1500
  start_jitter:
  - 0.8
  - 0.8
  - 0.6
  random_start_gate: 0.5
  random_start_pose: 0.0
  start_pose_distance:
  - 1.5
  - 8.0
  start_pose_bearing_deg: 75.0
  start_pose_height: 2.0
  start_pose_heading_deg: 60.0
  max_gates: 10
  observation: state
  observation_frame: world
  gate_distance_cap: 0.0
  gates_observed: 2
  image:
    camera:
      width: 84
      height: 84
      hfov_deg: 90.0
      tilt_deg: 30.0
      near: 0.05
      offset:
      - 0.0
      - 0.0
      - 0.0
    gates: 3
    levels: []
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
  weight_decay: 0.0
  normalize_advantages: true
  update_norm: true
  bptt: 25
  compile: false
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
    actor: mlp
    lstm_hidden: 128
    cnn_channels:
    - 16
    - 32
    - 32
    cnn_kernels:
    - 8
    - 4
    - 3
    cnn_strides:
    - 4
    - 2
    - 1
    embedding: 128
    cnn_keypoints: false
    cnn_previous_action: false
    bf16: false
tasks:
  tracks:
  - splits
  generator: ''
  mix: {}
  generator_config: ''
  generator_overrides: {}
  pool_size: 64
  seed: 0
  testset_seed: 0
  switching:
    rule: never
    min_length: null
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
  replay:
    p: 0.0
    size: 128
    window: 20
    min_crash_rate: 2.0
    max_replays: 3
  sequence: []
  sequence_steps: 0
  eap: null
validation:
  every: 0
  tracks: []
  runs: 4
  steps: 1000
  seed: 0
  scale: 1
