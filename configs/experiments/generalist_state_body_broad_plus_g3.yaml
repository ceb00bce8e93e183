# generalist_state_body_broad_plus observing three gates ahead instead of the paper's two
# (env.gates_observed: the third gate's corners from the second's, 52 values): on the
# development set the broad mix's crashes clip the frame of the gate it flies at, reached late in
# a turn; with the gate after next in view it can set up a slalom's or hairpin's line one gate
# earlier. One change against generalist_state_body_broad_plus's 5e7 snapshot: the same seed and
# budget.
# Reproduce: agileflight train configs/experiments/generalist_state_body_broad_plus_g3.yaml threads=1
extends: generalist_state_body_broad_plus.yaml
run: generalist_state_body_broad_plus_g3
total_env_steps: 50000000
env:
  gates_observed: 3
