# The committed vision generalist (models/generalist_vision/): the first one's distillation
# (generalist_vision.yaml: its student, camera, tracks, seed and schedule) from a stronger
# teacher, the 5e8 generalist fine-tuned to keep its next gate in the student's image
# (teacher_in_view_broad_plus.yaml, committed as models/generalist_vision/teacher.pt).
# Reproduce:
#   agileflight train configs/experiments/teacher_in_view_broad_plus.yaml threads=1
#   cp runs/teacher_in_view_broad_plus/checkpoints/latest.pt models/generalist_vision/teacher.pt
#   agileflight distill --config configs/experiments/generalist_vision_broad_plus.yaml threads=1 keep_checkpoints=80
extends: generalist_vision.yaml
run: generalist_vision_broad_plus
teacher: models/generalist_vision/teacher.pt
