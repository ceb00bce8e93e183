# The widest training distribution of this project from scratch, in the body frame: the
# loops stage's generator mix (paper's splines, wide splines, racing elements, wide elements,
# loops) and start poses (a quarter of the episodes from a random pose in front of a random
# gate), with the observation seen from the drone, for the paper's 5e8 env-steps. Its 5e7
# snapshot (step_0050M.pt, and best_val.pt as it stood then) is the comparison at the ablation
# rows' budget with the body-frame row (the paper's tracks only) and the main row; the adaptive
# learning rate does not depend on the total, so that snapshot is what a 5e7 run ends with.
# Reproduce: agileflight train configs/experiments/generalist_state_body_broad.yaml threads=1
#            (resume after a stop: the same command with --resume)
extends: generalist_state_loops.yaml
run: generalist_state_body_broad
init_from: ""
total_env_steps: 500000000
env:
  observation_frame: body
# Result at 5e7 env-steps (docs/results.md, "The broad mix in the body frame"; 25 runs per track, seed 0):
# validation pick (best_val.pt as it stood at 5e7: 4.10e7 env-steps): in-family S_pw 0.2577 / 89.8 %,
# out-of-family 0.1426 / 53.6 %; step_0050M.pt: 0.2526 / 88.8 %, 0.1376 / 50.1 %.
# Evaluated with: agileflight eval --checkpoint runs/generalist_state_body_broad/checkpoints/best_val_0050M.pt
#   --tracks configs/testset configs/testset_oof --runs 25 --seed 0 --json docs/ablation_body_broad/eval_best_val_0050M.json
#   (best_val_0050M.pt: best_val.pt copied when step_0050M.pt appeared; step_0050M.pt -> eval_step_0050M.json)
# Seed 1, a 5e7 run (agileflight experiment run generalist_state_body_broad total_env_steps=5e7 threads=1 --seeds 1;
#   agileflight experiment eval generalist_state_body_broad --seeds 1): pick (4.61e7) 0.2511 / 87.5 %, 0.1485 / 56.2 %;
#   final 0.2561 / 88.9 %, 0.1568 / 58.6 % (docs/ablations/generalist_state_body_broad_s1*.json).
# Seed 0 stopped at 1.254e8 env-steps; its best_val.pt (8.7e7) is models/generalist_state_body_broad/, with the
#   run's full state (resume.pt) and how to resume it in that folder's README.
