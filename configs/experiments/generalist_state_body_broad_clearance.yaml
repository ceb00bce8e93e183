# The broad mix in the body frame, trained to pass gates with room to spare: the frames are
# 0.1 m nearer the drone in training (env.sim.gate.clearance: its 0.15 m collision radius
# counts as 0.25 m against frames, not the ground; evaluation and validation fly without it).
# On a development set of out-of-family-style tracks (docs/results.md, "Where the body-frame
# generalist crashes") 13 of the 14 crashes of generalist_state_body_broad clip the frame of
# the gate it flies at, a median 0.65 m off its centre, where 0.6 m is the limit. One change
# against that run's 5e7 snapshot: the same seed and budget.
# Reproduce: agileflight train configs/experiments/generalist_state_body_broad_clearance.yaml threads=1
extends: generalist_state_body_broad.yaml
run: generalist_state_body_broad_clearance
total_env_steps: 50000000
env:
  sim:
    gate:
      clearance: 0.1
# Result (docs/results.md, "Passing gates with room to spare"; 25 runs per track, seed 0):
# validation pick (4.61e7): in-family S_pw 0.2617 / 89.5 %, out-of-family 0.1541 / 57.4 %;
# final (5e7): 0.2552 / 86.6 %, 0.1557 / 58.0 %.
# Evaluated with: agileflight eval --checkpoint runs/generalist_state_body_broad_clearance/checkpoints/best_val.pt
#   --tracks configs/testset --runs 25 --seed 0 --json docs/ablation_body_broad_clearance/eval_best_val_testset.json
#   (and configs/testset_oof -> eval_best_val_testset_oof.json; latest.pt -> eval_final_*.json)
