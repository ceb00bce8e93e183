# The state generalist, third stage: generalist_state_any_start.yaml continued from its
# 2e8-env-step snapshot with a floor on the action standard deviation. Stage 2's validation
# went flat from about 1e8 env-steps on while its std fell to 0.023 and the adaptive
# learning rate to 1.1e-4: the policy had stopped exploring. The floor (0.05, about half of
# where the 5e7-step ablation rows end) keeps it exploring; everything else is stage 2's.
# Result (docs/results.md, "A floor on the action std"): the validation score rose, the test
# sets did not follow.
# Reproduce (three stages):
#   agileflight train configs/experiments/generalist_state.yaml threads=1            (step_0100M.pt)
#   agileflight train configs/experiments/generalist_state_any_start.yaml threads=1  (step_0200M.pt)
#   agileflight train configs/experiments/generalist_state_min_std.yaml threads=1
extends: generalist_state_any_start.yaml
run: generalist_state_min_std
init_from: runs/generalist_state_any_start/checkpoints/step_0200M.pt
total_env_steps: 100000000
snapshot_every: 25000000
ppo:
  network:
    min_std: 0.05
