# A state teacher for the vision student from the 5e8 generalist (models/generalist_state/,
# generalist_state_body_broad_plus.yaml): teacher_in_view.yaml's fine-tuning (a penalty of 0.05
# per step while the next gate's centre is outside the student's 120-degree image, 2e7
# env-steps at the paper's fine-tuning rate) applied to the stronger generalist (in-family test
# set 97.2 % against the body-frame generalist's 92.7 %).
# Reproduce: agileflight train configs/experiments/teacher_in_view_broad_plus.yaml threads=1
extends: generalist_state_body_broad_plus.yaml
run: teacher_in_view_broad_plus
init_from: models/generalist_state/model.pt
total_env_steps: 20000000
snapshot_every: 0
env:
  reward:
    view: -0.05
  image:
    camera:                # the student's camera (generalist_vision_distill.yaml)
      hfov_deg: 120.0
      tilt_deg: 30.0
ppo:
  lr: 2.0e-4               # the paper's fine-tuning rate
  lr_max: 2.0e-4           # the adaptive schedule may lower it, never raise it above that
