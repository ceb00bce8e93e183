# Fine-tuning the generalist on SplitS (the paper: 1e8 env-steps at learning rate 2e-4): the ST
# setup of st_splits.yaml, started from the generalist's networks and normalizer with a fresh optimizer.
# Reproduce: agileflight train configs/experiments/ft_splits.yaml threads=1 --init-from models/generalist_state_spline/model.pt
extends: st_splits.yaml
run: ft_splits
total_env_steps: 20000000
ppo:
  lr: 2.0e-4
  lr_max: 2.0e-4          # the adaptive schedule may lower it, never raise it above the paper's rate
