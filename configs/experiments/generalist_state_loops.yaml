# The state generalist, a stage with loops: generalist_state_any_start.yaml's validation pick
# (models/generalist_state_any_start/) continued with a quarter of the tracks from
# `elements_loops` (configs/tracks/generator.yaml): racing elements whose corners are mostly
# loops, a gate on the way into a corner, the U-turn beyond it and a gate on the way back
# beside the first, passed the other way. On the validation set's own out-of-family tracks the
# policy flies straight at the next gate when it lies behind or beside the last one, and hits
# its frame (a Lissajous lobe, a hairpin). 17 % of elements_loops' consecutive gate pairs are
# turn-backs (the way to the next gate more than 90 deg off either gate's axis), against 4-11 %
# in stage 2's mix and 45 % in Lissajous figures (`python scripts/turn_backs.py`,
# docs/turn_backs.json: 40 validation-stream tracks per generator). The start poses stay
# stage 2's (the widened stage moved them and lost Lissajous tracks; this one changes one thing).
# Reproduce (after the two stages of generalist_state_any_start.yaml, or from its committed model):
#   agileflight train configs/experiments/generalist_state_loops.yaml threads=1
extends: generalist_state_any_start.yaml
run: generalist_state_loops
init_from: models/generalist_state_any_start/model.pt
total_env_steps: 50000000
snapshot_every: 10000000
tasks:
  mix: {spline: 0.3, spline_wide: 0.2, elements: 0.15, elements_wide: 0.1, elements_loops: 0.25}
validation:
  runs: 4
  scale: 2               # twice the default validation set: 16 spline + 16 out-of-family tracks
# Result (docs/results.md, "Loops"; 25 runs per track, seed 0):
# validation pick at 2.05e7 env-steps: in-family S_pw 0.1969 / 73.9 %, out-of-family 0.1329 / 50.3 %;
# final (5e7): 0.2205 / 86.3 %, 0.1367 / 52.1 %. Not adopted (validation does not pick the final).
# Evaluated with: agileflight eval --checkpoint runs/generalist_state_loops/checkpoints/best_val.pt
#   --tracks configs/testset --runs 25 --seed 0 --json docs/ablation_loops/eval_best_val_testset.json
#   (and configs/testset_oof -> eval_best_val_testset_oof.json; latest.pt -> eval_final_*.json)
