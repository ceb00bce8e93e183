# generalist_state_body_broad_plus with more of the racing elements in the mix: 0.7 of the
# tracks from the three element kinds instead of 0.5, the paper's splines 0.15 and the wide
# ones 0.15 instead of 0.3 and 0.2. The out-of-family racing elements stay at 42-56 % success
# at 5e7 env-steps in every one-change run while the spline tracks reach 87-93 %, and the
# validation success of the family part has been level since about 1e7: more practice on the
# elements, not more env-steps. One change against generalist_state_body_broad_plus's 5e7
# snapshot: the same seed and budget.
# Reproduce: agileflight train configs/experiments/generalist_state_body_broad_plus_elements.yaml threads=1
extends: generalist_state_body_broad_plus.yaml
run: generalist_state_body_broad_plus_elements
total_env_steps: 50000000
tasks:
  mix: {spline: 0.15, spline_wide: 0.15, elements: 0.25, elements_wide: 0.2, elements_loops: 0.25}
