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
