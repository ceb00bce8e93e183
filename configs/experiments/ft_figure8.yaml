# Fine-tuning the generalist on Figure8 (the paper: 1e8 env-steps at learning rate 2e-4): the ST
# setup of st_figure8.yaml, started from the generalist's networks and normalizer with a fresh optimizer.
# Reproduce: agileflight train configs/experiments/ft_figure8.yaml threads=1 --init-from models/generalist_state_spline/model.pt
extends: st_figure8.yaml
run: ft_figure8
total_env_steps: 20000000
ppo:
  lr: 2.0e-4
  lr_max: 2.0e-4          # the adaptive schedule may lower it, never raise it above the paper's rate
