# The first vision generalist (models/generalist_vision_body_broad/): the distillation of
# generalist_vision_distill.yaml from the in-view teacher (teacher_in_view.yaml, committed as
# models/generalist_vision_body_broad/teacher.pt), for 360 iterations (4.6e6 env-steps) with the
# regression's learning rate falling linearly from 3e-4 to 3e-5: at a constant 3e-4 the
# student's validation success swung between 19 % and 75 % from one validation to the next.
# Validation on twice the default set (16 spline + 16 out-of-family tracks, 2 runs each) every
# 20 iterations picks best_val.pt.
# Reproduce:
#   agileflight train configs/experiments/teacher_in_view.yaml threads=1
#   cp runs/teacher_in_view/checkpoints/latest.pt models/generalist_vision_body_broad/teacher.pt
#   agileflight distill --config configs/experiments/generalist_vision.yaml threads=1
extends: generalist_vision_distill.yaml
run: generalist_vision
teacher: models/generalist_vision_body_broad/teacher.pt
total_env_steps: 4608000
dagger:
  lr: 3.0e-4
  lr_final: 3.0e-5
  bf16: false              # emulated at 0.15x float32 on CPUs without AVX-512 BF16 or AMX
validation:
  every: 20
  runs: 2
  scale: 2
