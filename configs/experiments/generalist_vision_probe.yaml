# The committed vision generalist's distillation (generalist_vision.yaml) with the gate probe:
# the student's image embedding also regresses the teacher's normalized gate vectors (the 24
# values past [R~, v, w, previous action] of its observation) through a linear head, with
# weight 1 beside the action loss (dagger.probe_weight). On its own flight the committed student
# fits the teacher's labels at 0.0275 per action, an MLP on its state values without the image
# at 0.0217, one that also gets the next gate's centre at 0.0100 (docs/vision.md, "What the
# student reads from its image").
# Measured: the mean of iterations 300-360 flies 35.5 % of the development set (weight 1) and
# 38.7 % (weight 0.1) against the committed model's 50.5 % (docs/vision.md): not adopted.
# Reproduce: agileflight distill --config configs/experiments/generalist_vision_probe.yaml threads=1 keep_checkpoints=80
extends: generalist_vision.yaml
run: generalist_vision_probe
dagger:
  probe_weight: 1.0
