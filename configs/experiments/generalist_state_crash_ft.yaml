# The committed 5e8 generalist (models/generalist_state/) trained on with three times the crash
# penalty (-12 instead of the paper's -4), nothing else changed: its out-of-family failures are
# frames clipped at full speed in the turn onto a gate, and a policy that pays more for a crash
# may keep more margin on the layouts it has never seen. It continues the run's full state
# (optimizer, adaptive learning rate, task set, env slots), so there is no fresh-optimizer jump.
# Reproduce: mkdir -p runs/generalist_state_crash_ft/checkpoints
#            cp models/generalist_state/model.pt runs/generalist_state_crash_ft/checkpoints/latest.pt
#            agileflight train configs/experiments/generalist_state_crash_ft.yaml threads=1 --resume
extends: generalist_state_body_broad_plus.yaml
run: generalist_state_crash_ft
total_env_steps: 600000000
env:
  reward:
    crash: -12.0
# Result (docs/results.md, "Three times the crash penalty"; both development sets, 25 runs per
# track, seed 0): a mean of 64.5 %, 65.2 % and 64.5 % after 1e7, 2e7 and 3e7 env-steps against the
# start's 66.8 %; stopped at 3.25e7, not adopted.
