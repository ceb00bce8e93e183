# The state generalist, a stage with the uniform generator in the mix: generalist_state_loops.yaml
# (from models/generalist_state_any_start/, same budget, seed, start poses and validation set)
# with a fifth of the tracks drawn by the paper's uniform generator, taken from the spline
# families. Uniform tracks place gates anywhere in the arena with any heading: 74 % of their
# consecutive gate pairs are turn-backs (the way to the next gate more than 90 deg off either
# gate's axis), against 17 % in elements_loops and 45 % in Lissajous figures
# (`python scripts/turn_backs.py`, docs/turn_backs.json). The loops stage did not teach the
# policy to turn round for a gate behind it (Lissajous 10 %); this one changes one thing:
# far more such pairs in training.
# Reproduce (from the committed model of generalist_state_any_start.yaml):
#   agileflight train configs/experiments/generalist_state_uniform_mix.yaml threads=1
extends: generalist_state_loops.yaml
run: generalist_state_uniform_mix
tasks:
  mix: {spline: 0.2, spline_wide: 0.1, elements: 0.15, elements_wide: 0.1, elements_loops: 0.25, uniform: 0.2}
# Result (docs/results.md, "The uniform generator in the mix"; 25 runs per track, seed 0):
# validation pick at 1.54e7 env-steps: in-family S_pw 0.1951 / 73.9 %, out-of-family 0.1372 / 51.5 %;
# final (5e7): 0.1929 / 72.3 %, 0.1195 / 46.1 %. Not adopted.
# Evaluated with: agileflight eval --checkpoint runs/generalist_state_uniform_mix/checkpoints/best_val.pt
#   --tracks configs/testset --runs 25 --seed 0 --json docs/ablation_uniform_mix/eval_best_val_testset.json
#   (and configs/testset_oof -> eval_best_val_testset_oof.json; latest.pt -> eval_final_*.json)
