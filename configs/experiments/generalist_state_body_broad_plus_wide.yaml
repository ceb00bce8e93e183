# generalist_state_body_broad_plus with networks of 256 x 256 instead of the paper's 128 x 128
# (actor and critic). Flown on fresh tracks of its own training mix, the broad mix succeeds on
# every spline track and fails whole tracks of the racing elements and loops it trains on, run
# after run the same ones, and its validation score has been level since about 1e7 env-steps:
# one small network for every layout may be what limits it. One change against
# generalist_state_body_broad_plus's 5e7 snapshot: the same seed and budget.
# Reproduce: agileflight train configs/experiments/generalist_state_body_broad_plus_wide.yaml threads=1
#            snapshot_every=10000000
# Trained on past 5e7 toward 5e8: the same command with total_env_steps=500000000 --resume.
# Result (docs/results.md, "Wider networks and turnarounds from the start"; both development sets,
# 25 runs per track, seed 0): 69.4 % at 5e7, 72.4 % at 6e7 (the most of any checkpoint so far),
# 66.5 %, 68.0 % and 68.0 % at 7e7, 8e7 and 9e7; the 6e7 snapshot on the test sets: in-family 93.6 % (S_pw 0.2630), out-of-family
# 68.4 % (S_pw 0.1724), against the committed 5e8 generalist's 97.2 % and 70.4 %.
extends: generalist_state_body_broad_plus.yaml
run: generalist_state_body_broad_plus_wide
total_env_steps: 50000000
ppo:
  network:
    actor_hidden: [256, 256]
    critic_hidden: [256, 256]
