# Catastrophic forgetting: one policy trained on the four core tracks in sequence, each in
# isolation for a quarter of the budget (every slot flies the current track).
# Reproduce: agileflight train configs/experiments/forgetting.yaml threads=1
extends: generalist_state_paper.yaml
run: forgetting
total_env_steps: 50000000      # the ablation rows' budget
tasks:
  generator: ""
  sequence: [figure8, bigs, kidney, splits]
  sequence_steps: 12500000
validation:                # success on every core track as it goes (the forgetting figure)
  every: 10
  tracks: [figure8, bigs, kidney, splits]
  runs: 4
# Result (docs/results.md, docs/ablations/forgetting.png): each track is learned within 5e6
# env-steps of its stretch; Figure8 and BigS are lost a few 10^6 env-steps into the next one and
# never flown again; Kidney flickers while SplitS trains; SplitS is not learned in 1.25e7.
