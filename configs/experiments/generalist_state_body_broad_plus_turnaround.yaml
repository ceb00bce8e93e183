# generalist_state_body_broad_plus with turnarounds in its hairpin and loop kinds: a gate beside
# the way in that faces back, so the drone flies past it, turns round and comes back through it
# from its far side (docs/tracks.md, "Turnarounds"). On both development sets the 5e8 generalist
# flies 88 % of the tracks without such a gate and 38 % of those with one (docs/far_side/). One
# change against generalist_state_body_broad_plus's 5e7 snapshot: the same seed and budget.
# Reproduce: agileflight train configs/experiments/generalist_state_body_broad_plus_turnaround.yaml threads=1
extends: generalist_state_body_broad_plus.yaml
run: generalist_state_body_broad_plus_turnaround
total_env_steps: 50000000
tasks:
  generator_overrides:
    elements: {stack_top_drop: [0.0, 2.0]}
    # none, tight, split-s, hairpin, loop, turnaround
    elements_wide: {stack_top_drop: [0.0, 2.0], corner_weights: [0.15, 0.3, 0.15, 0.25, 0.0, 0.15]}
    elements_loops: {stack_top_drop: [0.0, 2.0], corner_weights: [0.05, 0.15, 0.1, 0.15, 0.3, 0.25]}
# Result (docs/results.md, "Wider networks and turnarounds from the start"; 25 runs per track,
# seed 0): development sets 63.7 % (seed 7; the three together at 5e7: 74.7 %) and 54.4 % (seed 8);
# the all-turnaround tracks 44.5 % (the committed generalist: 17.5 %). Not adopted.
