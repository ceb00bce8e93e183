# The broad mix in the body frame with the three changes that each lifted out-of-family success
# at 5e7 env-steps, together, for the paper's 5e8 env-steps: the gate distance capped at 10 m
# (generalist_state_body_broad_cap), split-S dives at every height
# (generalist_state_body_broad_dives) and 0.1 m of frame clearance in training
# (generalist_state_body_broad_clearance). Its 5e7 snapshot (step_0050M.pt, and best_val.pt as it
# stood then) compares with those three and with generalist_state_body_broad at the same seed and
# budget; the adaptive learning rate does not depend on the total.
# Reproduce: agileflight train configs/experiments/generalist_state_body_broad_plus.yaml threads=1
#            (resume after a stop: the same command with --resume)
extends: generalist_state_body_broad.yaml
run: generalist_state_body_broad_plus
total_env_steps: 500000000
env:
  gate_distance_cap: 10.0
  sim:
    gate:
      clearance: 0.1
tasks:
  generator_overrides:
    elements: {stack_top_drop: [0.0, 2.0]}
    elements_wide: {stack_top_drop: [0.0, 2.0]}
    elements_loops: {stack_top_drop: [0.0, 2.0]}
