"""The cluster's library side: what the services compute, without the network.

- `config`: `ClusterConfig`, the `cluster:` section of a run's YAML (router endpoint, slots,
  policy lag, timings), and `DEFAULT_ROUTER`, the endpoint when nothing says otherwise.
- `run_config`: `ClusterRunConfig`, a TrainConfig plus that section: the config of every
  service and of the wire's config/1; `load_cluster_run_config` reads it strictly.
- `wire`: every message the services exchange, encoded, decoded and validated (msgpack, arrays only).
- `learner`: `LearnerCore`, batches of rollouts -> PPO updates -> weights and checkpoints.
- `actor`: `ActorCore`, a worker's slots stepped by a copy of the actor.
- `task_manager`: `TaskManagerCore`, the task set shared by every worker's slots.

services/ wires these to Zenoh sessions; nothing here imports Zenoh or services/. This file
imports none of its modules, so that services can take `config` (DEFAULT_ROUTER) without torch
or the cores. `agileflight.training` imports nothing of the cluster.
"""
