"""The observation and action layout of an exported policy, as JSON beside the model file.

The order is that of `agileflight.envs.observation.state_observation`; `tests/test_export.py`
checks every name against the values the env puts at its index.
"""
from __future__ import annotations

import json
from pathlib import Path

import torch

from agileflight.envs.racing import EnvConfig
from agileflight.rl.normalizer import RunningNorm
from agileflight.sim.model import load_quad

AXES = ("x", "y", "z")
CORNERS = ("top_left", "top_right", "bottom_right", "bottom_left")  # as seen when flying through


def _entry(name: str, unit: str, frame: str, meaning: str, lo: float | None = None, hi: float | None = None) -> dict:
    return {"name": name, "unit": unit, "frame": frame, "meaning": meaning,
            "range": None if lo is None else [lo, hi]}


def observation_entries(frame: str = "world", gates: int = 2) -> list[dict]:
    """The 16 + 12 * gates inputs in order (env.observation_frame: world or body;
    env.gates_observed); `range` is a hard bound where one exists, else null."""
    out = []
    if frame == "world":
        for col, axis in ((0, "x"), (1, "y")):
            for row in range(3):
                out.append(_entry(f"R_WB[{row}][{col}]", "1", "world",
                                  f"body {axis} axis in the world frame (column {col} of R_WB), {AXES[row]} component",
                                  -1.0, 1.0))
    else:
        out += [_entry(f"up_{a}", "1", "body", f"the world's up direction in the body frame (row 2 of R_WB), {a}",
                       -1.0, 1.0) for a in AXES]
        out += [_entry(f"next_gate_axis_{a}", "1", "body", f"the next gate's pass direction (unit), {a}", -1.0, 1.0)
                for a in AXES]
    out += [_entry(f"vel_{a}", "m/s", frame, f"linear velocity, {a}") for a in AXES]
    out += [_entry(f"omega_{a}", "rad/s", "body", f"body rate about body {a}") for a in AXES]
    out += [_entry(f"prev_action_{n}", "1", "-", f"previous action entry {i} (as applied: clamped)", -1.0, 1.0)
            for i, n in enumerate(("thrust", "roll_rate", "pitch_rate", "yaw_rate"))]
    for c in CORNERS:
        out += [_entry(f"next_gate_{c}_minus_drone_{a}", "m", frame,
                       f"{c} corner of the next gate's opening minus the drone position, {a}") for a in AXES]
    before = "next_gate"
    for k in range(1, gates):
        gate = "gate_after" if k == 1 else f"gate_{k}_after"
        words = "the gate after the next" if k == 1 else f"the gate {k} after the next"
        for c in CORNERS:
            out += [_entry(f"{gate}_{c}_minus_{before}_{c}_{a}", "m", frame,
                           f"{c} corner of {words} minus the same corner of the gate before it, {a}")
                    for a in AXES]
        before = gate
    return out


def action_entries(env_cfg: EnvConfig) -> list[dict]:
    """The 4 outputs, each in [-1, 1], with what the env maps it to for this checkpoint's drone."""
    quad = load_quad(env_cfg.sim.quad)
    thrust_max = 4.0 * quad.thrust_max
    out = [{"name": "thrust", "range": [-1.0, 1.0],
            "maps_to": {"quantity": "collective thrust", "unit": "N", "range": [0.0, thrust_max],
                        "formula": f"(a + 1) / 2 * {thrust_max:g}"}}]
    for axis, name, rate in zip(AXES, ("roll_rate", "pitch_rate", "yaw_rate"), quad.max_rates):
        out.append({"name": name, "range": [-1.0, 1.0],
                    "maps_to": {"quantity": f"body-rate setpoint about body {axis}", "unit": "rad/s",
                                "range": [-float(rate), float(rate)], "formula": f"a * {float(rate):g}"}})
    return out


def layout(env_cfg: EnvConfig, norm: RunningNorm, source: str, env_steps: int, fmt: str) -> dict:
    entries = observation_entries(env_cfg.observation_frame, env_cfg.gates_observed)
    std = torch.sqrt(norm.var + norm.eps).tolist()
    for e, m, s in zip(entries, norm.mean.tolist(), std):
        # what the folded normalization does with the raw value: (x - mean) / std, clipped to +-clip
        e["norm_mean"], e["norm_std"] = m, s
    return {
        "format": fmt,
        "checkpoint": source,
        "env_steps": env_steps,
        "input": {"name": "obs", "shape": ["batch", len(entries)], "dtype": "float32",
                  "normalization": {"clip": norm.clip, "note": "folded in: feed raw values"}},
        "output": {"name": "action", "shape": ["batch", 4], "dtype": "float32",
                   "note": "deterministic action (the Gaussian's mean) clamped to [-1, 1]"},
        "control_period_s": env_cfg.sim.control_dt,
        "quad": env_cfg.sim.quad,
        "conventions": "SI units, world frame z up, quaternions [w, x, y, z]; R_WB maps body to world",
        # the corner vectors of a gate farther than this are shortened to it (its shape kept): feed them so
        "gate_distance_cap_m": env_cfg.gate_distance_cap,
        "observation": [{"index": i, **e} for i, e in enumerate(entries)],
        "action": [{"index": i, **e} for i, e in enumerate(action_entries(env_cfg))],
    }


def layout_path(model_path: str | Path) -> Path:
    return Path(model_path).with_suffix(".json")


def write_layout(model_path: str | Path, doc: dict) -> Path:
    path = layout_path(model_path)
    path.write_text(json.dumps(doc, indent=1) + "\n")
    return path
