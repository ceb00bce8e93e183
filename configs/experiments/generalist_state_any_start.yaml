# The state generalist, second stage: generalist_state.yaml continued from its 10^8-env-step
# snapshot with a quarter of the training episodes starting from a random pose in front of a
# random gate (1.5-8 m away, up to 75 deg off its axis, +-2 m in height, heading up to 60 deg
# off facing it) instead of 2 m behind it, facing it. Tracks people design start wherever
# they like; generated tracks all start lined up with gate 0, and a policy that has only seen
# that flies past a first gate it meets at an angle.
# Reproduce (two stages):
#   agileflight train configs/experiments/generalist_state.yaml threads=1     (writes step_0100M.pt at 1e8)
#   agileflight train configs/experiments/generalist_state_any_start.yaml threads=1
extends: generalist_state.yaml
run: generalist_state_any_start
init_from: runs/generalist_state/checkpoints/step_0100M.pt
total_env_steps: 400000000
env:
  random_start_gate: 0.25
  random_start_pose: 0.25
