# Single-track (ST) baseline on SplitS with the second drone, UZH's "kolibri" (configs/quads/kolibri.yaml:
# 0.22 kg, 14 N, thrust-to-weight 6.5): the same PPO setup as st_splits.yaml.
# Reproduce: agileflight train configs/experiments/st_splits_kolibri.yaml threads=1
# (the committed model was trained in three sittings: 3e7 env-steps, then --resume to 6e7 and 9e7)
extends: st_splits.yaml
run: st_splits_kolibri
total_env_steps: 90000000
env:
  sim:
    quad: kolibri
