# Domain randomization for out-of-family robustness: the three together's committed
# 7e7-env-step snapshot (models/generalist_state/step_0070M.pt) continued for 5e7 env-steps
# with each slot's drone drawn once within +-10 % of mass, inertia and thrust and +-20 % of
# drag (env.sim.randomization; evaluation flies the nominal drone). The unseen families crash
# where a faster lap arrives too late in the turn onto a gate; a policy that cannot know
# its exact thrust-to-weight keeps a margin for it. Everything else is the run's own
# (its snapshots at 8e7-1.2e8 are the comparison without randomization).
# Result (docs/results.md, "Randomized dynamics"; both development sets, 25 runs, seed 0): the
# mean success of seeds 7 and 8 stays at 64.8-66.4 % against the start's 65.9 %; not adopted.
# Reproduce: agileflight train configs/experiments/generalist_state_dr.yaml threads=1
#   agileflight tracks testset --family oof --seed 7 --out runs/dev7   (and --seed 8 --out runs/dev8)
#   then, for m in 0010 0020 0030 0040 0050 and d in 7 8:
#   agileflight eval --checkpoint runs/generalist_state_dr/checkpoints/step_${m}M.pt --tracks "runs/dev$d/oof-*.yaml"
#       --runs 25 --seed 0 --json docs/ablation_dr/eval_step_${m}M_dev$d.json
extends: generalist_state_body_broad_plus.yaml
run: generalist_state_dr
init_from: models/generalist_state/step_0070M.pt
total_env_steps: 50000000
snapshot_every: 10000000
env:
  sim:
    randomization: {mass: 0.1, inertia: 0.1, thrust: 0.1, drag: 0.2}
ppo:
  lr: 3.0e-4               # where the adaptive rate stood in the run at 7e7 (2.96e-4)
