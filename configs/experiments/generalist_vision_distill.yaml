# The vision-based generalist by teacher-student distillation (DAgger): a state generalist
# (--teacher) labels every state the student visits with its deterministic action; the
# student, the CNN actor of generalist_vision_ppo.yaml (84 x 84 image of the next three gates
# beside R~, v, omega and its previous action), regresses its mean action on the last
# iterations' samples. The student flies the teacher's action with probability
# beta = 0.8^iteration (per slot and step): the first iteration is the teacher's flight.
# The teacher is the generalist trained with random start poses (models/generalist_state_any_start/):
# the student's own flight leaves the teacher's path at once, and that teacher has flown from
# off-path poses. The dataset keeps 40 iterations: with 8, students of either teacher passed
# 1.5-1.8 gates per episode after 15-20 iterations; with 40 and this teacher, 3.7 after 78.
# Tracks from the teacher's own distribution (the paper's spline generator), never a test
# track, switched at random so that the dataset keeps covering new layouts.
# Reproduce: agileflight distill --teacher models/generalist_state_any_start/model.pt \
#              --config configs/experiments/generalist_vision_distill.yaml threads=1
# (continue a stopped run with --resume). The checkpoints read as training checkpoints:
#   agileflight eval --checkpoint runs/generalist_vision_distill/checkpoints/latest.pt --tracks configs/testset
run: generalist_vision_distill
teacher: models/generalist_state_any_start/model.pt
seed: 0
num_envs: 128
rollout_steps: 100
total_env_steps: 20000000
checkpoint_every: 5
env:                       # the teacher's world (generalist_state_paper.yaml) with the student's camera
  max_steps: 1500
  random_start_gate: 0.5
  sim:
    compile: true          # the fused sub-step (about 10 s once per process; ~7x faster on a CPU)
  observation: vision
  reward:
    kind: vision           # only the task set's switching reads the reward here
  image:
    gates: 3
    camera:                # configs/cameras/default.yaml
      width: 84
      height: 84
      hfov_deg: 120.0      # the teacher's flight keeps its next gate in a 90-degree view 66 % of the
                           # time, in a 120-degree one 78 % (128,000 and 38,400 samples of its flight)
      tilt_deg: 30.0
      near: 0.05
      offset: [0.0, 0.0, 0.0]
ppo:                       # the student's network (and a PPO to fine-tune it with, train --init-from)
  weight_decay: 1.0e-5
  network:
    actor: cnn
    cnn_channels: [16, 32, 32]
    cnn_kernels: [8, 4, 3]
    cnn_strides: [4, 2, 1]
    embedding: 128
    cnn_previous_action: true   # the teacher's action follows its previous one: without it the
                                # student fits its labels no better than from R~, v, w alone
    actor_hidden: [128, 128]
    critic_hidden: [128, 128]
    init_std: 0.5
dagger:
  beta_start: 1.0
  beta_decay: 0.8          # the teacher guides the first ~20 iterations (beta < 0.01 from iteration 21)
  beta_min: 0.0
  replay_iterations: 40    # 512,000 samples, 3.6 GB of images: the teacher-guided early flight stays in
  gradient_steps: 100
  minibatch: 512
  lr: 3.0e-4
  bf16: true               # the regression in bfloat16 (weights stay float32)
tasks:
  generator: spline
  pool_size: 128
  seed: 0
  testset_seed: 0
  switching:
    rule: random
    min_length: 5          # iterations on a track before it may switch
    random:
      p: 0.05
validation:                # the student on the validation set (never a test track); best_val.pt
  every: 20                # iterations (~2.6e5 env-steps)
  runs: 2
  steps: 1000
  seed: 0
