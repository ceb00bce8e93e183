# The SplitS specialist (models/st_splits/, 5.200 s) trained on for 2e7 env-steps with the
# reward of st_splits_opening.yaml (progress toward the gate's opening, no pay for a centred
# pass): whether a policy that flies the centre-seeking line learns to use the opening.
# Not in the paper.
# Reproduce: agileflight train configs/experiments/st_splits_opening_ft.yaml threads=1
extends: st_splits_opening.yaml
run: st_splits_opening_ft
init_from: models/st_splits/model.pt
total_env_steps: 20000000
