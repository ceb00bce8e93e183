# Environment as Policy (EaP) baseline: a second policy moves the gates of each slot's track every
# `every` iterations, rewarded for tracks of intermediate difficulty (docs/eap.md). The base
# layouts are the four core tracks. As in the paper's EaP row, thrust is limited to 6 N per motor
# (configs/quads/uzh_racing_6n.yaml).
# Reproduce: agileflight train configs/experiments/eap.yaml threads=1
extends: generalist_state_paper.yaml
run: eap
tasks:
  generator: ""
  tracks: [figure8, bigs, kidney, splits]
  eap: {every: 10}
env:
  sim:
    quad: uzh_racing_6n
