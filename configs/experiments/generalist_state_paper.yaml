# The paper's state-based generalist: one policy over a changing set of spline tracks from the
# paper's informed generator, switched by the Kalman flatness test, with L2 (weight decay 1e-5).
# The ablations (generalist_state_*.yaml) extend it. It trained the first committed generalist
# (1e8 env-steps, see models/generalist_state_spline/README.md for its figures).
# Reproduce: agileflight train configs/experiments/generalist_state_paper.yaml threads=1
run: generalist_state_paper
seed: 0
num_envs: 1024
rollout_steps: 100
total_env_steps: 100000000
checkpoint_every: 25
env:
  max_steps: 1500
  random_start_gate: 0.5
  sim:
    compile: true
ppo:
  epochs: 5
  minibatch: 16384
  lr: 3.0e-4
  lr_schedule: adaptive
  lr_max: 1.0e-3
  kl_target: 0.01
  weight_decay: 1.0e-5
  network:
    actor_hidden: [128, 128]
    critic_hidden: [128, 128]
    init_std: 0.5
tasks:
  generator: spline
  pool_size: 128
  seed: 0
  testset_seed: 0
  switching:
    rule: kalman
    min_length: 100     # ~1000 iterations in 1e8 env-steps: a track lives at least 100 of them
