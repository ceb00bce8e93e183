# The committed vision student's distillation (generalist_vision.yaml: teacher, camera, schedule,
# seed) with keypoints in the encoder (network.cnn_keypoints): beside the flattened 7 x 7 map the
# embedding sees where each of the last layer's 32 channels peaks (a spatial soft-argmax) and
# how strongly. The committed student predicts its teacher's labels worse than an MLP that never
# sees the image (docs/vision.md, "What the student reads from its image"): it does not locate
# the gates, and locating is what a soft-argmax does between the map's cells.
# Result (docs/vision.md): imitates as well, flies the development set worse (the mean of
# iterations 180-220: 36.6 % against the committed run's 40.9 %); stopped at iteration 231, not adopted.
# Reproduce: agileflight distill --config configs/experiments/generalist_vision_keypoints.yaml threads=1 keep_checkpoints=80
extends: generalist_vision.yaml
run: generalist_vision_keypoints
ppo:
  network:
    cnn_keypoints: true
