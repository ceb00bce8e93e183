# The main row (generalist_state_paper.yaml) with the state observation in the body frame
# (env.observation_frame: body, agileflight/envs/observation.py): velocity and the gate vectors
# seen from the drone, the world's up direction and the next gate's pass direction in place of
# the first two columns of R_WB. Flight does not change when a track is turned about the
# vertical; in the paper's world frame the policy has to learn that for every heading, and a
# layout it saw at one heading is new at another. This row asks what that costs on both test
# sets: same config, budget and seed, one thing changed; compare with the main row's seeds.
# Reproduce: agileflight experiment run generalist_state_body_frame --seeds 0
extends: generalist_state_paper.yaml
run: generalist_state_body_frame
env:
  observation_frame: body
# Result (docs/results.md, "The paper's ablations"; 5e7 env-steps, seed 0; 25 runs per track, seed 0):
# validation pick at 1.54e7: in-family S_pw 0.2319 / 82.5 %, out-of-family 0.0509 / 17.4 %;
# final: 0.2536 / 82.5 %, 0.0769 / 23.6 % (the main row, world frame, 3 seeds: 0.1889 / 71.4 %, 0.0497 / 17.2 %).
# Evaluated with: agileflight experiment eval generalist_state_body_frame --seeds 0
