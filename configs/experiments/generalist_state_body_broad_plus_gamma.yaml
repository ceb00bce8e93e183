# generalist_state_body_broad_plus with a longer horizon: discount 0.995 instead of 0.99
# (about 4 s of flight instead of 2 s at 50 Hz). The broad mix's crashes come late in a turn
# onto a gate, where slowing down had to start a gate earlier. One change against
# generalist_state_body_broad_plus's 5e7 snapshot: the same seed and budget.
# Reproduce: agileflight train configs/experiments/generalist_state_body_broad_plus_gamma.yaml threads=1
extends: generalist_state_body_broad_plus.yaml
run: generalist_state_body_broad_plus_gamma
total_env_steps: 50000000
ppo:
  gamma: 0.995
