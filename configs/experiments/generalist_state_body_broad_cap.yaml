# The broad mix in the body frame with the relative gate positions capped at 10 m
# (env.gate_distance_cap; 10 m is the 99th percentile of the gate distances this mix trains on),
# trained with the cap from scratch rather than the cap applied after training. The same seed
# and budget as generalist_state_body_broad's 5e7 snapshot, so the two compare side by side.
# Reproduce: agileflight train configs/experiments/generalist_state_body_broad_cap.yaml threads=1
# Result (docs/results.md, "Trained with the gate distance capped"; 25 runs per track, seed 0):
# validation pick (4.61e7): in-family S_pw 0.2552 / 88.5 %, out-of-family 0.1512 / 57.6 %;
# final (5e7): 0.2603 / 92.7 %, 0.1554 / 61.0 %.
# Evaluated with: agileflight eval --checkpoint runs/generalist_state_body_broad_cap/checkpoints/best_val.pt
#   --tracks configs/testset --runs 25 --seed 0 --json docs/ablation_body_broad_cap/eval_best_val_testset.json
#   (and configs/testset_oof -> eval_best_val_testset_oof.json; latest.pt -> eval_final_*.json)
extends: generalist_state_body_broad.yaml
run: generalist_state_body_broad_cap
total_env_steps: 50000000
env:
  gate_distance_cap: 10.0
