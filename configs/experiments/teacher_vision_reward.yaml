# A state teacher for the vision student: the state generalist (models/generalist_state_spline/)
# fine-tuned with the paper's VB reward column, whose progress term pays only as much as the
# camera faces the next gate (the view factor rho). The state generalist keeps the next gate
# out of the 90-degree view in a third of its flight, where the student cannot see what the
# teacher reacts to; the hope was a teacher that flies facing its gates. It did not: after
# 1.3e7 env-steps its next gate was in view 67 % of the time (66 % before; docs/vision.md).
# Reproduce: agileflight train configs/experiments/teacher_vision_reward.yaml threads=1
extends: generalist_state_paper.yaml
run: teacher_vision_reward
init_from: models/generalist_state_spline/model.pt
total_env_steps: 25000000
env:
  reward:
    kind: vision           # the VB column: 0.8, 4.0, -1.0, -4.0, -0.01, -0.05, -0.01, -0.01, 0.01
  image:
    camera:                # the student's camera (configs/cameras/default.yaml): rho reads its tilt
      tilt_deg: 30.0
ppo:
  lr: 2.0e-4               # the paper's fine-tuning rate
validation:
  every: 50                # iterations (~5e6 env-steps)
  runs: 4
  steps: 1000
  seed: 0
