"""Crazyflow side of `make bench-peers`: env-steps/s of crazyflow's batched `Sim`.

Standalone on purpose: it is run as a file path by the python of `.venv-peers` (crazyflow, JAX,
MuJoCo), so it imports only crazyflow, jax and numpy and never agileflight.

    .venv-peers/bin/python agileflight/bench/crazyflow_peer.py '{"envs": 256, "seconds": 1, "repeats": 3}'

prints one JSON line: {"envs", "env_steps_per_s", "peak_rss_mb", "repeats", ...}.

What one env-step is, to match agileflight's `bench sim`:
- one drone per world (`n_worlds=envs`, `n_drones=1`), i.e. N independent environments;
- one 0.02 s control step = `sim.step(10)` at `freq=500` Hz physics;
- control mode `Control.body_rate`: the command is [wx, wy, wz, collective thrust in N], the same
  body-rate + collective-thrust action agileflight takes. crazyflow 0.4 has this mode (it needs the
  `first_principles` dynamics, crazyflow's default, which also model the rotor speeds). It is the
  closest to agileflight's action; `attitude` (roll/pitch/yaw angles + thrust) adds an outer angle
  loop and `state` a position loop, so they are further off. The onboard body-rate controller runs
  at `body_rate_freq=500` Hz on the command held for the whole control step, and the command is
  set anew (`sim.body_rate_control`) before every control step, as an RL loop does;
- integrator RK4 by default (agileflight integrates with RK4 sub-steps); `--integrator euler` is
  crazyflow's own default and about 4x fewer dynamics evaluations;
- JIT warm-up (compilation of `step(10)`) before timing, and `jax.block_until_ready` on the new
  state after every control step inside the timed region (an RL loop needs the observation).
Not included on the crazyflow side: agileflight's gate-passing/crash checks and resets of crashed
drones (crazyflow only clips drones at the floor), so crazyflow does somewhat less work per step.
"""
from __future__ import annotations

import json
import os
import resource
import statistics
import sys
import time

os.environ.setdefault("JAX_PLATFORMS", "cpu")

CONTROL_DT = 0.02  # s, one env-step
PHYSICS_FREQ = 500  # Hz, crazyflow dynamics rate


def measure(envs: int, seconds: float = 2.0, repeats: int = 5, integrator: str = "rk4", seed: int = 0) -> dict:
    import crazyflow  # first: it sets SCIPY_ARRAY_API before anything imports scipy
    import jax
    import numpy as np
    from crazyflow import Control, Dynamics, Sim
    from crazyflow.sim.integration import Integrator

    substeps = round(CONTROL_DT * PHYSICS_FREQ)  # 10 physics steps per control step
    sim = Sim(
        n_worlds=envs,
        n_drones=1,
        control=Control.body_rate,
        dynamics=Dynamics.first_principles,
        integrator=Integrator(integrator),
        freq=PHYSICS_FREQ,
        body_rate_freq=PHYSICS_FREQ,
        force_torque_freq=PHYSICS_FREQ,
        device="cpu",
    )
    # Start in the air (crazyflow starts drones on the floor), as agileflight's bench does at 3 m.
    start = sim.data.states.replace(pos=sim.data.states.pos.at[..., 2].set(3.0))
    sim.data = sim.data.replace(states=start)
    sim.build_default_data()
    mass = float(np.asarray(sim.data.params.mass).reshape(-1)[0])
    rng = np.random.default_rng(seed)
    cmd = np.zeros((envs, 1, 4), dtype=np.float32)
    cmd[..., :3] = (rng.random((envs, 1, 3)) - 0.5) * 0.2  # small body rates, rad/s
    cmd[..., 3] = mass * 9.81  # hover thrust, N
    cmd = jax.device_put(cmd, sim.device)

    def one() -> None:
        sim.body_rate_control(cmd)
        sim.step(substeps)
        jax.block_until_ready(sim.data.states.pos)

    for _ in range(5):  # warm-up: JIT compilation of step(substeps) and the control setter
        one()
    rates = []
    for _ in range(repeats):
        n, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            one()
            n += 1
        rates.append(n * envs / (time.perf_counter() - t0))
    if not np.isfinite(np.asarray(sim.data.states.pos)).all():
        raise RuntimeError("crazyflow states became non-finite")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return {
        "envs": envs,
        "env_steps_per_s": statistics.median(rates),
        "peak_rss_mb": round(peak, 1),
        "repeats": repeats,
        "crazyflow": getattr(crazyflow, "__version__", "?"),
        "jax": jax.__version__,
        "control": "body_rate",
        "dynamics": "first_principles",
        "integrator": integrator,
        "physics_hz": PHYSICS_FREQ,
        "substeps": substeps,
        "platform": jax.devices()[0].platform,
    }


if __name__ == "__main__":
    print(json.dumps(measure(**json.loads(sys.argv[1]))))
