"""Evaluate a policy on a track set with the paper's protocol.

Deterministic policy (the Gaussian's mean), jittered starts (±0.8 m in x, y and ±0.6 m in
z by default), `runs` runs per track, `steps` control steps each, nominal quad model. All
runs of all tracks fly as one batch; a run stops counting at its first crash.

The actor's type comes from the checkpoint's config: a CNN actor (the vision agent) flies an
env that renders its onboard images, whatever else the checkpoint's env config says.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import torch

from agileflight.config import from_dict
from agileflight.envs.observation import ACTION_DIM, PROPRIO_DIM, obs_dim
from agileflight.envs.racing import CRASH_NAMES, EnvConfig, RacingEnv
from agileflight.eval.metrics import RunResult, overall, track_summary
from agileflight.rl.checkpoint import load_checkpoint
from agileflight.rl.ppo import PPO, PPOConfig
from agileflight.sim.gates import GateGeometry
from agileflight.sim.model import Randomization
from agileflight.tracks.track import Track


@dataclass
class Policy:
    """What evaluation needs of a checkpoint: a PPO (actor + normalizer) and its env config."""

    ppo: PPO
    env_cfg: EnvConfig
    env_steps: int
    source: str


def make_ppo(ppo_cfg: PPOConfig, env_cfg: EnvConfig, device="cpu", init_action: torch.Tensor | None = None) -> PPO:
    """The PPO of a run's configs; a CNN actor gets the env's image size and sees the
    observation's first PROPRIO_DIM values ([R~, v, w]) beside the image, and the previous
    action after them with network.cnn_previous_action."""
    cam = env_cfg.image.camera
    state_dim = PROPRIO_DIM + (ACTION_DIM if ppo_cfg.network.cnn_previous_action else 0)
    return PPO(obs_dim(env_cfg.gates_observed), RacingEnv.act_dim, ppo_cfg, device, init_action,
               image_shape=(cam.height, cam.width), actor_state_dim=state_dim)


def load_policy(path: str, device: str = "cpu") -> Policy:
    ckpt = load_checkpoint(path, device)
    if "ppo" not in ckpt or "config" not in ckpt:
        raise ValueError(f"checkpoint {path}: not an agileflight training checkpoint (no 'ppo'/'config')")
    cfg = ckpt["config"]
    env_cfg = from_dict(EnvConfig, cfg.get("env", {}), "config.env")
    ppo_cfg = from_dict(PPOConfig, cfg.get("ppo", {}), "config.ppo")
    ppo = make_ppo(ppo_cfg, env_cfg, device)
    ppo.load_state_dict(ckpt["ppo"])
    return Policy(ppo, env_cfg, int(ckpt.get("env_steps", 0)), str(path))


def evaluation_env_config(cfg: EnvConfig, steps: int, jitter: tuple[float, float, float], compile: bool,
                          max_gates: int = 0, vision: bool = False) -> EnvConfig:
    """The env a policy is evaluated in; `vision`: it renders the onboard images (a CNN actor)."""
    c = copy.deepcopy(cfg)
    c.observation = "vision" if vision else "state"  # render only for an actor that looks
    c.max_gates = max(c.max_gates, max_gates)  # published layouts may have more gates than training saw
    c.max_steps = steps + 1  # a run is never truncated inside the evaluation window
    c.random_start_gate = 0.0
    c.start_jitter = tuple(jitter)
    c.sim.randomization = Randomization()
    c.sim.gate = GateGeometry()  # the world is the evaluation's, whatever the policy trained with
    c.sim.compile = compile
    return c


def evaluate(
    policy: Policy,
    tracks: list[Track],
    runs: int = 25,
    steps: int = 1000,
    seed: int = 0,
    jitter: tuple[float, float, float] = (0.8, 0.8, 0.6),
    record: bool = False,
    compile: bool = False,
    progress=None,
) -> dict:
    """Fly every track `runs` times; returns the JSON-able result (and trajectories if `record`)."""
    slots = [t for t in tracks for _ in range(runs)]
    cfg = evaluation_env_config(policy.env_cfg, steps, jitter, compile, max(t.num_gates for t in tracks),
                                vision=policy.ppo.vision)
    env = RacingEnv(cfg, slots, policy.ppo.device, seed=seed)
    obs = env.reset(training=False)
    n = len(slots)
    alive = torch.ones(n, dtype=torch.bool)
    crashed = torch.zeros(n, dtype=torch.bool)
    cause = torch.zeros(n, dtype=torch.long)
    laps = torch.zeros(n, dtype=torch.long)
    gates = torch.zeros(n, dtype=torch.long)
    best = torch.full((n,), float("inf"))
    traj = np.zeros((steps + 1, n, 3), dtype=np.float32) if record else None
    if record:
        traj[0] = env.sim.state.pos.cpu().numpy()
    ppo = policy.ppo
    if ppo.recurrent:  # an LSTM actor carries its state; no slot restarts inside the window
        state, starts = ppo.initial_state(n), torch.ones(n, dtype=torch.bool)
    for t in range(steps):
        if ppo.recurrent:
            action, _, state = ppo.act_recurrent(obs, state, starts, deterministic=True)
            starts = torch.zeros(n, dtype=torch.bool)
        else:
            action, _ = ppo.act(obs, deterministic=True, images=env.image)
        obs, _, term, _, info = env.step(action)
        term = term.cpu()
        laps += (info["lap_done"].cpu() & alive).long()
        gates += (info["passed"].cpu() & alive).long()
        lap_t = info["lap_time"].cpu()
        best = torch.where(alive & info["lap_done"].cpu(), torch.minimum(best, lap_t), best)
        newly = term & alive
        crashed |= newly
        cause = torch.where(newly, info["crash_cause"].cpu(), cause)
        if record:
            # a finished run keeps its last position (the env has already put it back at the start)
            finished = (~alive | term).numpy()
            traj[t + 1] = np.where(finished[:, None], traj[t], env.sim.state.pos.cpu().numpy())
        alive &= ~term
        if progress is not None:
            progress(t + 1, steps)
        if not bool(alive.any()):
            if record:  # every run has ended: each keeps its last position to the window's end
                traj[t + 2:] = traj[t + 1]
            break

    summaries, results = [], []
    for i, track in enumerate(tracks):
        rows = range(i * runs, (i + 1) * runs)
        rr = [RunResult(int(laps[j]), bool(crashed[j]), float(best[j]), CRASH_NAMES[int(cause[j])], int(gates[j])) for j in rows]
        results.append(rr)
        summaries.append(track_summary(track.name, rr))
    out = {**overall(summaries), "runs": runs, "steps": steps, "seed": seed, "checkpoint": policy.source,
           "env_steps": policy.env_steps, "tracks": summaries}
    if policy.env_cfg.gate_distance_cap > 0:  # the observation was changed for this evaluation or by training
        out["gate_distance_cap"] = policy.env_cfg.gate_distance_cap
    if record:
        out["_trajectories"] = traj
        out["_crashed"] = crashed.numpy()
    return out
