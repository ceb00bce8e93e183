"""The in-process trainer's `--resume`: N iterations straight against N/2, a stop right after
a checkpoint, and `Trainer(..., resume=True)` for the rest. Weights (torch.equal), optimizer,
normalizer and every logged figure that is not a clock must come out the same.

A checkpoint holds the PPO state, the task set, the torch RNG, the counters and the
environment's slots (drone states, step counters, next gates, episode sums, its random
streams; a recurrent actor's memory), so an episode that straddles the checkpoint goes on
after the resume as it would have without the stop.
"""
import json

import pytest
import torch

from agileflight.config import from_dict
from agileflight.training.config import TrainConfig
from agileflight.training.trainer import Trainer

ENVS, STEPS, ITERS = 8, 10, 4  # 4 iterations of 8 slots x 10 steps; the stop is after iteration 2
CLOCKS = {"time", "wall_s", "env_steps_per_s", "collect_frac"}  # wall-clock figures, never compared


def tiny(lr_schedule: str, max_steps: int, jitter: float, actor: str = "mlp") -> TrainConfig:
    return from_dict(TrainConfig, {
        "run": "r", "seed": 3, "num_envs": ENVS, "rollout_steps": STEPS, "total_env_steps": ENVS * STEPS * ITERS,
        "threads": 1, "log_every_s": 0.0, "checkpoint_every": ITERS // 2,
        "env": {"max_steps": max_steps, "start_jitter": [jitter] * 3, "sim": {"compile": False}},
        "ppo": {"minibatch": 40, "epochs": 2, "lr_schedule": lr_schedule,
                "network": {"actor": actor, "actor_hidden": [16, 16], "critic_hidden": [16, 16]}},
        "tasks": {"tracks": ["oval"]},
    })


class Stop(Exception):
    """Stands for the process being killed right after a checkpoint was written."""


def straight(cfg: TrainConfig, root) -> Trainer:
    t = Trainer(cfg, runs_dir=root, quiet=True)
    t.train()
    return t


def stopped_then_resumed(cfg: TrainConfig, root) -> Trainer:
    first = Trainer(cfg, runs_dir=root, quiet=True)
    save = first.save

    def save_then_stop():
        path = save()
        if first.iteration == ITERS // 2 and not getattr(first, "_stopped", False):
            first._stopped = True
            raise Stop
        return path

    first.save = save_then_stop
    with pytest.raises(Stop):
        first.train()
    assert first.iteration == ITERS // 2
    second = Trainer(cfg, runs_dir=root, quiet=True, resume=True)  # the same config, as `--resume` gives it
    assert second.iteration == ITERS // 2 and second.env_steps == ENVS * STEPS * ITERS // 2
    second.train()
    return second


def metrics(root) -> list[dict]:
    lines = [json.loads(s) for s in (root / "r" / "metrics.jsonl").read_text().splitlines()]
    return [{k: v for k, v in rec.items() if k not in CLOCKS} for rec in lines]


def same_figures(a: list[dict], b: list[dict]) -> bool:
    """Equal records, NaN equal to NaN (an iteration without finished episodes logs NaN)."""
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if x.keys() != y.keys():
            return False
        for k in x:
            if not (x[k] == y[k] or (x[k] != x[k] and y[k] != y[k])):
                return False
    return True


def compare(a: Trainer, b: Trainer, root_a, root_b) -> None:
    sa, sb = a.ppo.state_dict(), b.ppo.state_dict()
    for net in ("actor", "critic"):
        for name, w in sa[net].items():
            assert torch.equal(w, sb[net][name]), f"{net}.{name} differs after the resume"
    for k in ("mean", "var"):
        assert torch.equal(sa["norm"][k], sb["norm"][k]), f"normalizer {k} differs"
    assert sa["norm"]["count"] == sb["norm"]["count"]
    assert sa["version"] == sb["version"] == ITERS and sa["lr"] == sb["lr"]
    for ga, gb in zip(a.ppo.optimizer.state_dict()["state"].values(), b.ppo.optimizer.state_dict()["state"].values()):
        assert torch.equal(ga["exp_avg"], gb["exp_avg"]) and torch.equal(ga["exp_avg_sq"], gb["exp_avg_sq"])
    ma, mb = metrics(root_a), metrics(root_b)
    assert [m["iteration"] for m in ma] == list(range(1, ITERS + 1))
    assert same_figures(ma, mb), [
        {k: (x[k], y.get(k)) for k in x if x[k] != y.get(k)} for x, y in zip(ma, mb) if x != y]


@pytest.mark.parametrize("lr_schedule", ["adaptive", "linear"])
def test_resume_is_bit_for_bit_when_no_episode_straddles_the_checkpoint(tmp_path, lr_schedule):
    # episodes of 10 steps, one per rollout, and starts without jitter: the reset that
    # train() makes on resume puts every drone where the straight run's auto-reset put it
    cfg = tiny(lr_schedule, max_steps=STEPS, jitter=0.0)
    a = straight(cfg, tmp_path / "a")
    b = stopped_then_resumed(cfg, tmp_path / "b")
    ma = metrics(tmp_path / "a")
    assert all(m["crash_rate"] == 0.0 and m["episodes"] == ENVS for m in ma), "precondition: no crash moves an episode end"
    assert a.ppo.lr != cfg.ppo.lr  # the schedule moved, so restoring it is part of what is checked
    compare(a, b, tmp_path / "a", tmp_path / "b")


@pytest.mark.parametrize("actor", ["mlp", "lstm"])
def test_resume_is_bit_for_bit_when_episodes_straddle_the_checkpoint(tmp_path, actor):
    cfg = tiny("adaptive", max_steps=15, jitter=0.3, actor=actor)  # the stop (step 20) falls inside the second episode
    a = straight(cfg, tmp_path / "a")
    b = stopped_then_resumed(cfg, tmp_path / "b")
    compare(a, b, tmp_path / "a", tmp_path / "b")


def test_eta_reads_as_days_hours_minutes():
    from agileflight.training.trainer import eta

    assert [eta(5), eta(252), eta(3900), eta(2 * 86400 + 3 * 3600 + 5), eta(-3)] == \
        ["0m05s", "4m12s", "1h05m", "2d03h", "0m00s"]


def test_sigterm_ends_a_training_process_after_its_iteration_with_the_checkpoint_saved(tmp_path):
    """A background run ignores Ctrl-C: SIGTERM stops `agileflight train` between iterations,
    with latest.pt at the last logged iteration, and --resume goes on from there."""
    import signal
    import subprocess
    import sys
    import time

    import yaml

    from agileflight.config import to_dict
    from agileflight.rl.checkpoint import load_checkpoint
    from procs import ROOT, child_env

    cfg = tiny("constant", 50, 0.0)
    cfg.total_env_steps = 10 ** 9  # far more than the test waits for
    cfg.checkpoint_every = 10 ** 6  # only the stop saves
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump(to_dict(cfg)))
    metrics = tmp_path / "r" / "metrics.jsonl"

    def train(*extra):
        return subprocess.Popen([sys.executable, "-m", "agileflight.cli", "train", str(config), *extra, "--runs-dir",
                                 str(tmp_path)], cwd=ROOT, env=child_env(), stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)

    p = train()
    try:
        deadline = time.monotonic() + 120
        while not (metrics.exists() and len(metrics.read_text().splitlines()) >= 2):
            assert p.poll() is None and time.monotonic() < deadline, "no iterations logged"
            time.sleep(0.2)
        p.send_signal(signal.SIGTERM)
        out, _ = p.communicate(timeout=60)
    finally:
        p.kill()
    assert p.returncode == 0, out
    assert "stopped (SIGTERM)" in out and "--resume" in out
    last = json.loads(metrics.read_text().splitlines()[-1])
    ck = load_checkpoint(tmp_path / "r" / "checkpoints" / "latest.pt")
    assert (ck["iteration"], ck["env_steps"]) == (last["iteration"], last["env_steps"])
    more = last["env_steps"] + ENVS * STEPS
    q = train(f"total_env_steps={more}", "--resume")
    try:
        out, _ = q.communicate(timeout=120)
    finally:
        q.kill()
    assert q.returncode == 0 and f"done: {more:,} env-steps" in out, out
