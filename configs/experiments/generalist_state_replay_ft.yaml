# Failed-track replay (generalist_state_replay.yaml) from the committed 5e8 generalist
# (models/generalist_state/): 2e7 env-steps on its own mix with a fresh optimizer at 1e-4, a
# track switched out while the policy still crashed on it coming back later with probability
# 0.3, at most 3 times. From 1.792e8 env-steps replay lifted the seed-7 development set to
# 85 % (from 67-78 %) within 5e7 env-steps, and the out-of-family test set did not follow
# (docs/results.md, "Failed-track replay"); here both development sets decide.
# Result (docs/results.md, "Failed-track replay from 5·10^8"; 25 runs, seed 0): both development
# sets 64.5 % and 64.7 % on average after 1e7 and 2e7 env-steps, against 66.8 %; not adopted.
# Reproduce: agileflight train configs/experiments/generalist_state_replay_ft.yaml threads=1
#   then, for m in 0010 0020 and d in 7 8: agileflight eval --checkpoint
#   runs/generalist_state_replay_ft/checkpoints/step_${m}M.pt --tracks "runs/dev$d/oof-*.yaml" --runs 25
#   --seed 0 --json docs/ablation_replay_ft/eval_step_${m}M_dev$d.json
extends: generalist_state_replay.yaml
run: generalist_state_replay_ft
init_from: models/generalist_state/model.pt
total_env_steps: 20000000
snapshot_every: 10000000
ppo:
  lr: 1.0e-4               # the 5e8 run ended at 8.8e-5 (adaptive); a fresh optimizer starts near it
