"""Success, lap times and the performance-weighted success score S_pw (appendix "Measuring Generalization").

A run succeeds when it completes at least one lap and never crashes; its score is
1 / (its fastest lap). A track's score is the mean score of its successful runs, and
S_pw is the mean over tracks of (success rate) x (track score).
"""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np


@dataclass
class RunResult:
    laps: int
    crashed: bool
    fastest_lap_s: float  # inf when no lap was completed
    crash_cause: str = ""
    gates: int = 0

    @property
    def success(self) -> bool:
        return self.laps >= 1 and not self.crashed


def track_summary(name: str, runs: list[RunResult]) -> dict:
    ok = [r for r in runs if r.success]
    laps = np.array([r.fastest_lap_s for r in ok], dtype=np.float64)
    n = len(runs)
    success = len(ok) / n if n else 0.0
    score = float(np.mean(1.0 / laps)) if len(ok) else 0.0
    return {
        "name": name,
        "runs": n,
        "success_rate": success,
        "crash_rate": (sum(r.crashed for r in runs) / n) if n else 0.0,
        "fastest_lap_s": float(laps.min()) if len(ok) else None,
        "mean_lap_s": float(laps.mean()) if len(ok) else None,
        "std_lap_s": float(laps.std()) if len(ok) else None,
        "score": score,
        "mean_gates": float(np.mean([r.gates for r in runs])) if n else 0.0,
        # what the crashed runs hit: gate (a frame), ground, bounds
        "crashes": dict(sorted(Counter(r.crash_cause for r in runs if r.crashed).items())),
    }


def s_pw(track_summaries: list[dict]) -> float:
    """Mean over tracks of success rate x track score."""
    if not track_summaries:
        return 0.0
    return float(np.mean([t["success_rate"] * t["score"] for t in track_summaries]))


def overall(track_summaries: list[dict]) -> dict:
    runs = sum(t["runs"] for t in track_summaries)
    succ = sum(t["success_rate"] * t["runs"] for t in track_summaries)
    return {"s_pw": s_pw(track_summaries), "success_rate": succ / runs if runs else 0.0,
            "tracks_flown": sum(1 for t in track_summaries if t["success_rate"] > 0)}


def fmt_s(x: float | None) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.3f}"
