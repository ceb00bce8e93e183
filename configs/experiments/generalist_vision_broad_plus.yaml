# The committed vision distillation (generalist_vision.yaml: its student, camera, tracks, seed
# and schedule) from the stronger teacher: the 5e8 generalist fine-tuned to keep its next gate in
# the student's image (teacher_in_view_broad_plus.yaml).
# Reproduce:
#   agileflight train configs/experiments/teacher_in_view_broad_plus.yaml threads=1
#   agileflight distill --config configs/experiments/generalist_vision_broad_plus.yaml threads=1 keep_checkpoints=80
extends: generalist_vision.yaml
run: generalist_vision_broad_plus
teacher: runs/teacher_in_view_broad_plus/checkpoints/latest.pt
