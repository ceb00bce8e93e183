# generalist_state_body_broad_plus with networks of 256 x 256 instead of the paper's 128 x 128
# (actor and critic). Flown on fresh tracks of its own training mix, the broad mix succeeds on
# every spline track and fails whole tracks of the racing elements and loops it trains on, run
# after run the same ones, and its validation score has been level since about 1e7 env-steps:
# one small network for every layout may be what limits it. One change against
# generalist_state_body_broad_plus's 5e7 snapshot: the same seed and budget.
# Reproduce: agileflight train configs/experiments/generalist_state_body_broad_plus_wide.yaml threads=1
extends: generalist_state_body_broad_plus.yaml
run: generalist_state_body_broad_plus_wide
total_env_steps: 50000000
ppo:
  network:
    actor_hidden: [256, 256]
    critic_hidden: [256, 256]
