# The control of generalist_state_wide_ft.yaml: the committed 5e8 generalist
# (models/generalist_state/) trained on for 3e7 env-steps on its own mix with a fresh optimizer
# at the same learning rate, its 128 x 128 networks kept.
# Reproduce: agileflight train configs/experiments/generalist_state_ft.yaml threads=1
extends: generalist_state_body_broad_plus.yaml
run: generalist_state_ft
init_from: models/generalist_state/model.pt
total_env_steps: 30000000
snapshot_every: 10000000
ppo:
  lr: 1.0e-4               # the 5e8 run ended at 8.8e-5 (adaptive); a fresh optimizer starts near it
