# The main row (generalist_state_paper.yaml) with every training episode starting at its track's
# start, as the paper describes it: no episodes 2 m behind a random gate (random_start_gate: 0
# instead of 0.5). Known as the effect of that setting on the ablation rows, which all keep 0.5.
# Reproduce: agileflight experiment run generalist_state_no_random_start --seeds 0
extends: generalist_state_paper.yaml
run: generalist_state_no_random_start
env:
  random_start_gate: 0.0
