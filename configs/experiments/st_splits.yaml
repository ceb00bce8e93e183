# Single-track (ST) baseline: one PPO policy trained on SplitS only.
# Reproduce: agileflight train configs/experiments/st_splits.yaml
run: st_splits
seed: 0
num_envs: 1024
rollout_steps: 100
total_env_steps: 60000000
checkpoint_every: 25
env:
  max_steps: 1500
  random_start_gate: 0.5      # half the episodes start before a random gate: escapes the wrong-side trap
  sim:
    compile: true
ppo:
  epochs: 5
  minibatch: 16384
  lr: 3.0e-4
  lr_schedule: adaptive
  lr_max: 1.0e-3
  kl_target: 0.01
  network:
    actor_hidden: [128, 128]
    critic_hidden: [128, 128]
    init_std: 0.5
tasks:
  tracks: [splits]
