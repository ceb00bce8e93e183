"""Checkpoint selection without the test sets: a small validation set flown during training.

The paper reports the best S_pw over training, which picks the checkpoint on the test set.
Here the pick is made on `testset.build_validation_set(seed)`: in-family spline tracks and
out-of-family tracks from their own seed stream (STREAM_VAL), which neither test set nor
training draws from. The score is the mean of the two parts' S_pw, so a policy cannot win
by specializing in one of them.
"""
from __future__ import annotations

import torch

from agileflight.envs.racing import EnvConfig
from agileflight.eval.evaluate import Policy, evaluate
from agileflight.rl.ppo import PPO
from agileflight.tracks.track import Track


class Validator:
    def __init__(self, seed: int = 0, runs: int = 4, steps: int = 1000,
                 tracks: tuple[list[Track], list[Track]] | None = None, scale: int = 1) -> None:
        if tracks is None:
            from agileflight.tracks.testset import build_validation_set

            tracks = build_validation_set(seed, scale=scale)
        self.in_family, self.out_of_family = tracks
        self.runs, self.steps, self.seed = runs, steps, seed
        self.per_track = False  # also log each track's success (the forgetting run's named tracks)

    @classmethod
    def on_tracks(cls, tracks: list[Track], seed: int = 0, runs: int = 4, steps: int = 1000) -> "Validator":
        """Validation on named tracks (all counted as in-family), each track's success logged."""
        v = cls(seed, runs, steps, tracks=(list(tracks), []))
        v.per_track = True
        return v

    @property
    def tracks(self) -> list[Track]:
        return self.in_family + self.out_of_family

    def __call__(self, ppo: PPO, env_cfg: EnvConfig, env_steps: int) -> dict:
        """Validation metrics (`val_*`) of the policy as it is now; `val_score` picks best_val.pt."""
        policy = Policy(ppo, env_cfg, env_steps, "training")
        with torch.no_grad():
            res = evaluate(policy, self.tracks, runs=self.runs, steps=self.steps, seed=self.seed)
        parts = {"in": res["tracks"][:len(self.in_family)], "oof": res["tracks"][len(self.in_family):]}
        out = {f"val_track_{r['name']}_success": r["success_rate"] for r in res["tracks"]} if self.per_track else {}
        for name, rows in parts.items():
            if not rows:
                out[f"val_{name}_s_pw"] = out[f"val_{name}_success"] = 0.0
                continue
            runs = sum(r["runs"] for r in rows)
            out[f"val_{name}_s_pw"] = sum(r["success_rate"] * r["score"] for r in rows) / len(rows)
            out[f"val_{name}_success"] = sum(r["success_rate"] * r["runs"] for r in rows) / runs
        out["val_score"] = (0.5 * (out["val_in_s_pw"] + out["val_oof_s_pw"]) if self.out_of_family
                            else out["val_in_s_pw"])
        return out
