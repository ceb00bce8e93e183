"""The metrics sink of a run: metrics.jsonl, and TensorBoard scalars when tensorboard is installed.

metrics.jsonl gets one JSON line per record, flushed at once, exactly as the trainer has
always written it. TensorBoard (`pip install agileflight[tensorboard]`) gets every finite
number of the record at step env_steps, under the names RL tooling uses: `losses/` for the
PPO update's terms, `eval/` for `val_*` and `eval_*` keys, `charts/` for everything else
(episode return, gates, laps, success, crashes, lap times, env-steps/s, action std, lr,
switches, tasks, p_switch_*, policy lag, reward_* terms, ...). A key keeps its own name
after the prefix, so what is found in metrics.jsonl is found under the same name there.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import TextIO

LOSSES = frozenset({"policy_loss", "value_loss", "entropy", "approx_kl", "clip_frac", "value_mean", "return_mean"})
EVAL_PREFIXES = ("val_", "eval_")
# bookkeeping, not curves: the step itself, clocks, counters and the learner's life id
NOT_SCALARS = frozenset({"env_steps", "time", "iteration", "version", "learner_life"})
INSTALL_HINT = "pip install 'agileflight[tensorboard]'"


def scalar_name(key: str) -> str | None:
    """The TensorBoard tag of a record key, or None for keys that are not curves."""
    if key in NOT_SCALARS:
        return None
    if key.startswith(EVAL_PREFIXES):
        return f"eval/{key}"
    if key in LOSSES:
        return f"losses/{key}"
    return f"charts/{key}"


def _summary_writer(directory: Path):
    """(writer, None), or (None, why TensorBoard logging is off)."""
    try:
        import tensorboard  # noqa: F401  (torch's writer needs it, and says so less plainly)
    except ImportError:
        return None, f"the tensorboard package is not installed ({INSTALL_HINT})"
    try:
        from torch.utils.tensorboard import SummaryWriter

        return SummaryWriter(log_dir=str(directory)), None
    except Exception as e:  # an incompatible tensorboard or protobuf
        return None, f"tensorboard is installed but its writer failed ({type(e).__name__}: {e})"


class MetricsLog:
    """Append records to `directory`/metrics.jsonl; with `tensorboard`, also to event files there."""

    def __init__(self, directory: str | Path, tensorboard: bool = True) -> None:
        self.dir = Path(directory)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.path = self.dir / "metrics.jsonl"
        self._file: TextIO | None = open(self.path, "a")
        self._writer = None
        self.tensorboard_off: str | None = None  # why TensorBoard is off, when it was asked for
        if tensorboard:
            self._writer, self.tensorboard_off = _summary_writer(self.dir)
            if self.tensorboard_off:
                print(f"TensorBoard logging is off: {self.tensorboard_off}", file=sys.stderr, flush=True)
        self._records = 0

    @property
    def tensorboard(self) -> bool:
        return self._writer is not None

    def write(self, record: dict) -> None:
        if self._file is None:
            raise ValueError(f"{self.path}: the metrics log is closed")
        self._file.write(json.dumps(record) + "\n")
        self._file.flush()
        self._records += 1
        if self._writer is None:
            return
        step = int(record.get("env_steps", self._records))
        walltime = record.get("time")
        for key, value in record.items():
            tag = scalar_name(key)
            if tag is None or not isinstance(value, (int, float)):
                continue
            if math.isfinite(value):  # NaN (no lap yet) and null leave a gap, as in the PNG
                self._writer.add_scalar(tag, float(value), step, walltime=walltime)
        self._writer.flush()  # a record comes every few seconds: TensorBoard shows it live

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def __enter__(self) -> "MetricsLog":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
