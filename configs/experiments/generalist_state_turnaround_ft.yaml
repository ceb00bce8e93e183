# The committed 5e8 generalist (models/generalist_state/) trained on with turnarounds in its
# hairpin and loop kinds: a gate beside the way in that faces back, so the drone flies past it,
# turns round and comes back through it from its far side (docs/tracks.md). On both development
# sets the model flies 88 % of the tracks without such a gate and 37 % of those with one, while
# on its own training mix it flies those as well as the rest (docs/far_side/): the far-side gates
# of curve-like layouts, close beside the way in, are what its training lacks. Everything else is
# the run's; it continues the run's full state (optimizer, adaptive learning rate, task set, env
# slots), so there is no fresh-optimizer jump.
# Reproduce: mkdir -p runs/generalist_state_turnaround_ft/checkpoints
#            cp models/generalist_state/model.pt runs/generalist_state_turnaround_ft/checkpoints/latest.pt
#            agileflight train configs/experiments/generalist_state_turnaround_ft.yaml threads=1 --resume
extends: generalist_state_body_broad_plus.yaml
run: generalist_state_turnaround_ft
total_env_steps: 600000000
tasks:
  generator_overrides:
    elements: {stack_top_drop: [0.0, 2.0]}
    # none, tight, split-s, hairpin, loop, turnaround
    elements_wide: {stack_top_drop: [0.0, 2.0], corner_weights: [0.15, 0.3, 0.15, 0.25, 0.0, 0.15]}
    elements_loops: {stack_top_drop: [0.0, 2.0], corner_weights: [0.05, 0.15, 0.1, 0.15, 0.3, 0.25]}
# Result (docs/results.md, "Turnarounds from 5·10^8"): both development sets a mean of 63.9 %,
# 64.9 % and 64.8 % after 1e7, 2e7 and 3e7 env-steps against the start's 66.8 %; the all-turnaround
# tracks 26.0 %, 26.0 % and 19.5 % against 17.5 %. Stopped at 3.05e7, not adopted.
