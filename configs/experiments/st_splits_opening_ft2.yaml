# The second stage of models/st_splits_opening/: the first stage's policy (st_splits_opening_ft.yaml
# with init_from_std=0.2, 5.120 s) trained on for 4e7 env-steps with the same reward, its
# action std set back to 0.2 at the start (it had fallen to 0.11): another search off the line
# it flies. Not in the paper.
# Reproduce (after the first stage's command in models/st_splits_opening/README.md):
#   agileflight train configs/experiments/st_splits_opening_ft2.yaml threads=1
extends: st_splits_opening_ft.yaml
run: st_splits_opening_ft2
init_from: runs/st_splits_opening_ft_std02/checkpoints/latest.pt
init_from_std: 0.2
total_env_steps: 40000000
snapshot_every: 10000000
