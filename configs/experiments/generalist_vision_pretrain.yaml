# The committed vision generalist's distillation (generalist_vision.yaml) after 40 iterations of
# encoder pretraining (dagger.pretrain_iterations): the teacher flies alone (beta = 1) and the
# student's CNN with a linear head regresses the teacher's normalized gate vectors, no action
# loss, at rate 1e-3 (dagger.pretrain_lr); then DAgger's 360 iterations as in the committed run
# (beta = 0.8^(i - 40), the regression's rate falling from 3e-4 to 3e-5 over the whole run's
# env-steps, so from 2.7e-4 at the first DAgger iteration). On the committed student's own
# flight its CNN adds nothing over its state values (docs/vision.md); the gate probe beside the
# action loss did not help either (generalist_vision_probe.yaml).
# Measured (docs/vision.md): it imitates better (training loss 0.0235 against 0.0275 over DAgger's
# iterations 160-220) but flies the development set worse: the mean of DAgger's iterations 180-220
# 32.3 % against the committed run's 40.9 %. Stopped at DAgger iteration 228; not adopted.
# Reproduce: agileflight distill --config configs/experiments/generalist_vision_pretrain.yaml threads=1 keep_checkpoints=80
extends: generalist_vision.yaml
run: generalist_vision_pretrain
total_env_steps: 5120000   # 40 + 360 iterations of 128 slots x 100 steps
dagger:
  pretrain_iterations: 40
  pretrain_lr: 1.0e-3
