# Capacity for the layouts the generalist still fails: the committed 5e8 generalist
# (models/generalist_state/) grown to 256 x 256 hidden units (actor and critic) without
# changing what it computes (init_from_widen: the new units start with zero fan-out) and
# trained on for 3e7 env-steps on its own mix. Flown on fresh tracks of that mix, the broad-mix
# policies fail whole element and loop tracks they train on, checkpoint after checkpoint:
# one 128 x 128 network for every layout may be what limits them.
# Result (docs/results.md, "Wider networks"; both development sets, 25 runs, seed 0): stopped
# at 1e7 env-steps, flying them as the source does (76.3 % and 57.9 % against 76.0 % and 57.6 %).
# Reproduce: agileflight train configs/experiments/generalist_state_wide_ft.yaml threads=1
#   then, for d in 7 8: agileflight eval --checkpoint runs/generalist_state_wide_ft/checkpoints/step_0010M.pt
#       --tracks "runs/dev$d/oof-*.yaml" --runs 25 --seed 0 --json docs/ablation_wide_ft/eval_step_0010M_dev$d.json
#   (runs/dev7, runs/dev8: agileflight tracks testset --family oof --seed 7 --out runs/dev7, and seed 8)
extends: generalist_state_body_broad_plus_wide.yaml
run: generalist_state_wide_ft
init_from: models/generalist_state/model.pt
init_from_widen: true
total_env_steps: 30000000
snapshot_every: 10000000
ppo:
  lr: 1.0e-4               # the 5e8 run ended at 8.8e-5 (adaptive); a fresh optimizer starts near it
