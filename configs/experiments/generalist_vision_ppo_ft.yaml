# PPO fine-tuning of the distilled vision student (models/generalist_vision_body_broad/model.pt) from pixels
# with the paper's asymmetric critic and VB reward: the objective is the flight itself, where
# DAgger's is the imitation loss averaged over its dataset (docs/vision.md: lower losses flew no
# better). The student's critic never learned and its action std is its network's init (0.5), so
# the run starts at a std of 0.05 and fits the critic alone for 10 iterations before the actor
# moves. Its input normalizer holds the statistics the student regressed on (from 12,800
# samples, which each rollout would move halfway). At 2e-4 the first actor update moved the
# policy by a KL of 21 (the std is small): the rate starts at 1e-5 and the KL target sets it.
# The student's camera, network and tracks (generalist_vision_distill.yaml); Kalman switching.
# Result (docs/vision.md): the development set's success fell from the student's 50.5 % to 47.3 %
# at iteration 20 and 36.6 % at 140; stopped at 145, not adopted.
# Reproduce: agileflight train configs/experiments/generalist_vision_ppo_ft.yaml threads=1
extends: generalist_vision_ppo.yaml
run: generalist_vision_ppo_ft
init_from: models/generalist_vision_body_broad/model.pt
init_from_std: 0.05
critic_warmup: 10
total_env_steps: 5120000   # 400 iterations of 128 slots x 100 steps
checkpoint_every: 10
keep_checkpoints: 60
env:
  image:
    camera:
      hfov_deg: 120.0
ppo:
  update_norm: false
  lr: 1.0e-5
  lr_min: 1.0e-6
  lr_max: 1.0e-4
  network:
    cnn_previous_action: true
validation:
  every: 20
  runs: 2
  scale: 2
