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
# Result (docs/results.md, "Split-S dives at every height"; 25 runs per track, seed 0):
# validation pick (4.10e7): in-family S_pw 0.2561 / 89.6 %, out-of-family 0.1456 / 56.4 %;
# final (5e7): 0.2607 / 92.5 %, 0.1519 / 56.8 %; SplitS 16 % and 100 % of the runs (6.26 s, 6.22 s).
# Evaluated with: agileflight eval --checkpoint runs/generalist_state_body_broad_dives/checkpoints/best_val.pt
#   --tracks configs/testset --runs 25 --seed 0 --json docs/ablation_body_broad_dives/eval_best_val_testset.json
#   (and configs/testset_oof -> eval_best_val_testset_oof.json; latest.pt -> eval_final_*.json)
