# A cluster small enough for tests on 2 cores: 8 slots, 20-step rollouts, tiny networks.
run: cluster_tiny
seed: 0
threads: 1
num_envs: 8
rollout_steps: 20
total_env_steps: 100000000
checkpoint_every: 2
keep_checkpoints: 3
log_every_s: 0.0
env:
  max_steps: 40               # short episodes: every rollout finishes some
  sim:
    compile: false
ppo:
  epochs: 1
  minibatch: 160
  network:
    actor_hidden: [16]
    critic_hidden: [16]
tasks:
  generator: spline           # generated tracks, switched by the Kalman rule (quickly, for the tests)
  pool_size: 8
  switching:
    rule: kalman
    min_length: 5
    kalman:
      epsilon: 0.5
      scale_warmup: 3
cluster:
  workers: 2                  # 4 slots each
  lease_ms: 1000
  liveliness_grace_s: 2.0
  batch_timeout_s: 20.0
  weights_timeout_s: 10.0
  task_state_every_s: 0.5
  status_every_s: 0.2
  warn_every_s: 0.0
  max_message_mb: 2.0         # the tests send a larger one, which must be dropped
