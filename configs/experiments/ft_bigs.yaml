# Fine-tuning the generalist on BigS (the paper: 1e8 env-steps at learning rate 2e-4): the ST
# setup of st_bigs.yaml, started from the generalist's networks and normalizer with a fresh optimizer.
# Reproduce: agileflight train configs/experiments/ft_bigs.yaml threads=1 --init-from models/generalist_state_spline/model.pt
extends: st_bigs.yaml
run: ft_bigs
total_env_steps: 20000000
ppo:
  lr: 2.0e-4
  lr_max: 2.0e-4          # the adaptive schedule may lower it, never raise it above the paper's rate
