# The 5e8 run of generalist_state_body_broad_plus.yaml, continued from its 1.792e8 env-steps
# (its resume.pt's networks and normalizer, a fresh optimizer and task set) with failed-track
# replay: a track the policy still crashed on when the flatness rule switched it out (2 or
# more crashes per 1000 env-steps over its last 20 iterations) comes back as a later new task
# with probability 0.3, at most 3 times (agileflight/curriculum/replay.py). Not in the paper.
# Why: the Kalman rule switches a track out when its reward is flat, and a track with one turn
# the policy cannot fly is flat too; from 1.1e8 to 1.8e8 env-steps the run's out-of-family
# validation S_pw stayed flat while the in-family one rose. 1.792e8 + 3.208e8 = 5e8 env-steps.
# The 1.792e8 state was models/generalist_state_body_broad_plus/resume.pt as committed in 6c9c22f:
#   mkdir -p runs/replay_start && git show 6c9c22f:models/generalist_state_body_broad_plus/resume.pt > runs/replay_start/resume.pt
# Reproduce: agileflight train configs/experiments/generalist_state_replay.yaml threads=1 snapshot_every=10000000
extends: generalist_state_body_broad_plus.yaml
run: generalist_state_replay
init_from: runs/replay_start/resume.pt
total_env_steps: 320800000
tasks:
  replay:
    p: 0.3
    size: 128
    window: 20
    min_crash_rate: 2.0
    max_replays: 3
ppo:
  lr: 2.0e-4               # where the adaptive rate stood in the run at 1.792e8 (1.98e-4)
