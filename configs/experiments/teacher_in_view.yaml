# A state teacher for the vision student that keeps its next gate in the camera's image:
# the body-frame generalist (models/generalist_state_body_broad/) fine-tuned with a penalty of
# 0.05 per step while the next gate's centre is outside the student's 120-degree image
# (env.reward.view; not in the paper). Neither the generalist nor the paper's VB reward keeps
# it there: the next gate is out of a 120-degree image in 23 % of the state generalist's
# flight (docs/vision.md), where the student cannot see what the teacher reacts to. About a
# quarter of what approaching at 10 m/s earns per step (1.0 per metre, 0.02 s steps).
# Reproduce: agileflight train configs/experiments/teacher_in_view.yaml threads=1
extends: generalist_state_body_broad.yaml
run: teacher_in_view
init_from: models/generalist_state_body_broad/model.pt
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
