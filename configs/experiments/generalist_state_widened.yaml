# The state generalist, a wider stage: generalist_state_any_start.yaml's validation pick
# (models/generalist_state_any_start/) continued with a training distribution that turns
# harder and starts anywhere:
# - a quarter of the tracks from `elements_wide` (configs/tracks/generator.yaml): racing
#   elements with hairpins (two gates side by side, passed in opposite directions) and more
#   tight corners. Tracks people design turn back within a few metres more often than any of
#   the generators of stage 1 makes them;
# - random start poses all round a gate (bearing up to 150 deg off its axis, so some lie
#   behind it) and up to 15 m away: a designed track may start far from gate 0, facing anywhere.
# Reproduce (after the two stages of generalist_state_any_start.yaml, or from its committed model):
#   agileflight train configs/experiments/generalist_state_widened.yaml threads=1
extends: generalist_state_any_start.yaml
run: generalist_state_widened
init_from: models/generalist_state_any_start/model.pt
total_env_steps: 50000000
snapshot_every: 10000000
env:
  start_pose_distance: [1.5, 15.0]
  start_pose_bearing_deg: 150.0
tasks:
  mix: {spline: 0.3, spline_wide: 0.25, elements: 0.2, elements_wide: 0.25}
validation:
  runs: 8                # twice stage 2's: a pick among close checkpoints needs the runs
# Result (docs/results.md, "Hairpins and starts all round a gate"; 25 runs per track, seed 0):
# validation pick at 2.05e7 env-steps: in-family S_pw 0.1984 / 77.4 %, out-of-family 0.1397 / 52.8 %
# (stage 2's pick: 0.2011 / 77.5 %, 0.1288 / 49.0 %); final: 0.1779 / 67.1 %, 0.1385 / 55.2 %.
# Evaluated with: agileflight eval --checkpoint runs/generalist_state_widened/checkpoints/best_val.pt
#   --tracks configs/testset --runs 25 --seed 0 --json docs/ablation_widened/eval_best_val_testset.json
#   (and configs/testset_oof -> eval_best_val_testset_oof.json; latest.pt -> eval_final_*.json)
