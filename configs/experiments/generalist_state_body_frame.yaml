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
