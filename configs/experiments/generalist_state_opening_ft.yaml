# The committed 5e8 generalist (models/generalist_state/) trained on for 2e7 env-steps on its
# own mix with the reward that made the SplitS specialists faster
# (models/st_splits_opening/): progress toward the nearest point of each gate's opening the
# drone can pass cleanly instead of its centre, and no pay for a centred pass
# (env.reward.progress_to: opening, gate_pass: 0), its action std set to 0.05 (from 0.014) to
# search off the lines it flies. Whether the generalist's laps on the core tracks come nearer
# the specialists' (Table 1), and what it costs out of family. Not in the paper.
# Result (docs/results.md, "The reward toward the openings"; 25 runs, seed 0): after 2e7 env-steps
# Figure8 and Kidney 0.02 s and 0.06 s faster, SplitS and BigS 0.04 s and 0.02 s slower, both
# development sets 64.4 % on average against 66.8 %; not adopted.
# Reproduce: agileflight train configs/experiments/generalist_state_opening_ft.yaml threads=1
#   then, for m in 0010 0020: agileflight eval --checkpoint runs/generalist_state_opening_ft/checkpoints/step_${m}M.pt
#       --tracks "runs/dev7/oof-*.yaml" --runs 25 --seed 0 --json docs/ablation_opening_ft/eval_step_${m}M_dev7.json
#   (the same for dev8, and --tracks configs/testset/{splits,figure8,bigs,kidney}.yaml for _core.json)
extends: generalist_state_body_broad_plus.yaml
run: generalist_state_opening_ft
init_from: models/generalist_state/model.pt
init_from_std: 0.05
total_env_steps: 20000000
snapshot_every: 10000000
env:
  reward:
    progress_to: opening
    gate_pass: 0.0
ppo:
  lr: 1.0e-4               # the 5e8 run ended at 8.8e-5 (adaptive); a fresh optimizer starts near it
