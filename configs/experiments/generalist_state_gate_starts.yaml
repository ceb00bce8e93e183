# The control for generalist_state_any_start.yaml: the same second stage from the same
# 10^8-env-step snapshot, with the first stage's starts (half the training episodes 2 m
# behind a random gate, facing it; no random poses). The two differ only in where training
# episodes start.
# Reproduce: agileflight train configs/experiments/generalist_state_gate_starts.yaml threads=1
extends: generalist_state_any_start.yaml
run: generalist_state_gate_starts
env:
  random_start_gate: 0.5
  random_start_pose: 0.0
