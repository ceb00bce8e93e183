"""The cluster's library side: what the services compute, without the network.

- `config`: the `cluster:` section of a train config (router endpoint, slots, policy lag, timings),
  and `DEFAULT_ROUTER`, the endpoint when nothing says otherwise.
- `wire`: every message the services exchange, encoded, decoded and validated (msgpack, arrays only).
- `learner`: `LearnerCore`, batches of rollouts -> PPO updates -> weights and checkpoints.
- `actor`: `ActorCore`, a worker's slots stepped by a copy of the actor.
- `task_manager`: `TaskManagerCore`, the task set shared by every worker's slots.

services/ wires these to Zenoh sessions; nothing here imports Zenoh or services/. This file
imports none of its modules, so that `agileflight.training` can take `config` without the cores.
"""
