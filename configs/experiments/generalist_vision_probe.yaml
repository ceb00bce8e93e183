# The committed vision generalist's distillation (generalist_vision.yaml) with the gate probe:
# the student's image embedding also regresses the teacher's normalized gate vectors (the 24
# values past [R~, v, w, previous action] of its observation) through a linear head, with
# weight 1 beside the action loss (dagger.probe_weight). On the committed student's own flight
# its CNN fits the teacher's labels at 0.025 per action against 0.027 from the state values
# alone: the image adds little; the next gate's centre alone would take an MLP to 0.009
# (docs/vision.md, "What the student reads from its image").
# Reproduce: agileflight distill --config configs/experiments/generalist_vision_probe.yaml threads=1 keep_checkpoints=80
extends: generalist_vision.yaml
run: generalist_vision_probe
dagger:
  probe_weight: 1.0
