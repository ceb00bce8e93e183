# generalist_state_body_broad.yaml in the paper's world frame: the loops stage's generator mix
# and start poses, from scratch, for 5e7 env-steps. The control for the body-frame run's 5e7
# snapshot: same config, budget and seed, one thing changed (env.observation_frame).
# Reproduce: agileflight train configs/experiments/generalist_state_broad.yaml threads=1
extends: generalist_state_loops.yaml
run: generalist_state_broad
init_from: ""
total_env_steps: 50000000
