# The broad mix in the body frame with split-S dives at every height: the racing-element kinds
# of the mix place a split-S's upper gate up to 2 m below the highest gate position
# (stack_top_drop, configs/tracks/generator.yaml keeps 0-0.5 m: dives near the ceiling only),
# so that the lower gate sits from 1 m up, as on SplitS (upper gate 3.4 m, lower 1.42 m), where
# generalist_state_body_broad dives into the ground in 24 of 25 runs. One change against that
# run's 5e7 snapshot: the same seed and budget.
# Reproduce: agileflight train configs/experiments/generalist_state_body_broad_dives.yaml threads=1
extends: generalist_state_body_broad.yaml
run: generalist_state_body_broad_dives
total_env_steps: 50000000
tasks:
  generator_overrides:
    elements: {stack_top_drop: [0.0, 2.0]}
    elements_wide: {stack_top_drop: [0.0, 2.0]}
    elements_loops: {stack_top_drop: [0.0, 2.0]}
