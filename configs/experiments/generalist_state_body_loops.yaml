# The loops stage (generalist_state_loops.yaml: racing elements, wide splines and loops in the
# mix, random start poses) in the body frame, continued from the body-frame row's final
# checkpoint (generalist_state_body_frame.yaml, 5e7 env-steps on the paper's spline tracks).
# The body-frame row beat every world-frame seed in-family; the loops stage holds the best
# out-of-family success so far. This stage asks whether the two add up.
# Reproduce (two stages):
#   agileflight experiment run generalist_state_body_frame --seeds 0
#   agileflight train configs/experiments/generalist_state_body_loops.yaml threads=1
extends: generalist_state_loops.yaml
run: generalist_state_body_loops
init_from: runs/generalist_state_body_frame_s0/checkpoints/latest.pt
env:
  observation_frame: body
# Result (docs/results.md, "The broad mix in the body frame"): stopped at 2.82e7 of its 5e7 env-steps. Its
# training episodes stayed at 2 % success (the same config from scratch: 35-44 % by then) and its
# validation out-of-family success at 6-16 %. The stopped checkpoint, 25 runs per track, seed 0:
# in-family S_pw 0.2531 / 83.0 %, out-of-family 0.0903 / 28.6 % (docs/ablation_body_loops/eval_stopped.json:
#   agileflight eval --checkpoint runs/generalist_state_body_loops/checkpoints/latest.pt
#     --tracks configs/testset configs/testset_oof --runs 25 --seed 0 --json docs/ablation_body_loops/eval_stopped.json)
