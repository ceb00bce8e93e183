# The SplitS specialist (st_splits.yaml) rewarded for approaching the gate's opening instead of
# its centre (env.reward.progress_to: opening) and without the pass term's pay for a centred
# pass (gate_pass: 0): nothing in the reward draws it to the centre. A point mass that must pass
# each gate's centre flies SplitS in 5.089 s at best, 0.38 s slower than one free to use the
# opening (4.709 s), and st_splits (5.200 s) flies within 2.2 % of that centre-passing lap.
# Not in the paper.
# Reproduce: agileflight train configs/experiments/st_splits_opening.yaml threads=1
extends: st_splits.yaml
run: st_splits_opening
total_env_steps: 30000000
env:
  reward:
    progress_to: opening
    gate_pass: 0.0
