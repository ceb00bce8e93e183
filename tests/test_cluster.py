"""The distributed service for real: router, learner, task manager and workers as separate
processes on loopback (a free port, no mocks of Zenoh), with tests/configs/cluster_tiny.yaml.

One cluster serves the whole module, in order: updates (workers started before the
learner), status, pull + eval, bad messages, a worker SIGKILLed, the task manager SIGKILLed
and restarted, the learner SIGKILLed and restarted. Every wait is bounded and every process
is killed in teardown whatever happens.
"""
from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from procs import CLUSTER_CONFIG as CONFIG, CLUSTER_RUN as RUN, ROOT, Procs, child_env, free_port, wait_for

pytestmark = pytest.mark.slow


class Cluster:
    def __init__(self, base: Path) -> None:
        self.base = base
        self.runs = base / "runs"
        self.logs = base / "logs"
        self.procs = Procs(self.logs)
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        self.run_dir = self.runs / RUN

    # -------------------------------------------------------------- processes
    def start(self, name: str, module: str, *args: str) -> subprocess.Popen:
        return self.procs.start(name, module, *args)

    def router(self):
        return self.start("router", "services.router", "--listen", self.endpoint)

    def learner(self, name="learner"):
        return self.start(name, "services.learner", "--config", str(CONFIG), "--router", self.endpoint,
                          "--runs-dir", str(self.runs))

    def task_manager(self, name="task-manager"):
        return self.start(name, "services.task_manager", "--config", str(CONFIG), "--router", self.endpoint,
                          "--runs-dir", str(self.runs))

    def worker(self, ident: str):
        return self.start(ident, "services.worker", "--router", self.endpoint, "--id", ident, "--lease-ms", "1000")

    def kill(self, name: str, sig=signal.SIGKILL) -> None:
        self.procs.kill(name, sig)

    def close(self) -> None:
        self.procs.close(grace_s=15.0)

    def alive(self, name: str) -> bool:
        return self.procs.alive(name)

    def logs_tail(self, n: int = 15) -> str:
        out = []
        for f in sorted(self.logs.glob("*.log")):
            lines = f.read_text(errors="replace").splitlines()[-n:]
            out.append(f"--- {f.name}\n" + "\n".join(lines))
        return "\n".join(out)

    # -------------------------------------------------------------- observing
    def cli(self, *args: str, timeout: float = 60) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "agileflight.cli", *args], cwd=ROOT, env=child_env(),
                              capture_output=True, text=True, timeout=timeout)

    def status(self) -> dict | None:
        r = self.cli("status", "--json", "--router", self.endpoint, "--run", RUN, "--timeout", "2", timeout=30)
        return json.loads(r.stdout) if r.returncode == 0 else None

    def version(self) -> int:
        """The learner's version from metrics.jsonl (cheap; status is the proof elsewhere)."""
        f = self.run_dir / "metrics.jsonl"
        if not f.exists():
            return -1
        lines = f.read_text().strip().splitlines()
        return json.loads(lines[-1])["version"] if lines else -1

    def wait(self, what: str, fn, timeout: float = 60.0, every: float = 0.5):
        return wait_for(what, fn, self.logs_tail, timeout, every)

    def wait_version(self, at_least: int, timeout: float = 60.0) -> int:
        return self.wait(f"learner version >= {at_least}", lambda: self.version() >= at_least and self.version(),
                         timeout, every=0.25)

    def wait_status(self, what: str, pred, timeout: float = 60.0) -> dict:
        def fn():
            s = self.status()
            return s if s is not None and pred(s) else None
        return self.wait(what, fn, timeout, every=0.5)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = Cluster(tmp_path_factory.mktemp("cluster"))
    try:
        c.router()
        # workers first: they must wait for the learner and the task manager
        c.worker("w0")
        c.worker("w1")
        time.sleep(1.0)
        c.learner()
        c.task_manager()
        # every test finds a cluster that trains and has checkpointed, whichever runs first
        index = c.run_dir / "checkpoints" / "index.json"
        c.wait("a checkpoint after the first updates",
               lambda: index.exists() and max(json.loads(index.read_text())["versions"], default=0) >= 2, timeout=120)
        yield c
    finally:
        c.close()


# ------------------------------------------------------------------------------ tests
def test_cluster_makes_updates(cluster):
    cluster.wait_version(5, timeout=120)
    s = cluster.wait_status("both workers in status", lambda s: len([w for w in s["workers"] if w["alive"]]) == 2)
    L, T = s["learner"], s["task_manager"]
    for k in ("version", "env_steps", "env_steps_per_s", "checkpoint"):
        assert k in L, k
    for k in ("slots", "switches", "tracks_generated"):
        assert k in T, k
    assert L["version"] >= 5 and L["env_steps"] >= 5 * 80 and L["env_steps_per_s"] > 0
    assert L["checkpoint"] and L["checkpoint"]["version"] >= 2
    assert sorted(w["id"] for w in s["workers"]) == ["w0", "w1"]
    assert all(len(w["slots"]) == 4 for w in s["workers"])
    assert len(T["slots"]) == 8 and T["num_slots"] == 8 and T["tracks_generated"] >= 8
    assert set(L["lag_histogram"]) == {"0"}  # synchronous: every sample acted by the current policy
    for w in ("w0", "w1"):
        assert "waiting for" in (cluster.logs / f"{w}.log").read_text()
    # the rich view renders too
    r = cluster.cli("status", "--router", cluster.endpoint, "--run", RUN, timeout=30)
    assert r.returncode == 0 and "learner" in r.stdout and "task manager" in r.stdout


def test_status_without_a_cluster_fails_clearly():
    r = subprocess.run([sys.executable, "-m", "agileflight.cli", "status", "--json", "--router",
                        f"tcp/127.0.0.1:{free_port()}", "--timeout", "1"], cwd=ROOT, env=child_env(),
                       capture_output=True, text=True, timeout=30)
    assert r.returncode != 0 and "no cluster" in r.stderr and not r.stdout


def test_pull_and_evaluate(cluster, tmp_path):
    from agileflight.rl.checkpoint import load_checkpoint

    out = tmp_path / "latest.pt"
    r = cluster.cli("pull", "--router", cluster.endpoint, "--run", RUN, "--out", str(out))
    assert r.returncode == 0, r.stderr
    ck = load_checkpoint(out)
    assert {"ppo", "config", "env_steps"} <= set(ck) and ck["ppo"]["version"] >= 1
    best = tmp_path / "best.pt"
    r = cluster.cli("pull", "--router", cluster.endpoint, "--run", RUN, "--best", "--out", str(best))
    assert r.returncode == 0, r.stderr
    for _ in range(5):  # kept versions rotate quickly with checkpoint_every 2: retry on a miss
        versions = json.loads((cluster.run_dir / "checkpoints" / "index.json").read_text())["versions"]
        r = cluster.cli("pull", "--router", cluster.endpoint, "--run", RUN, "--version", str(versions[-1]),
                        "--out", str(tmp_path / "v.pt"))
        if r.returncode == 0:
            break
    assert r.returncode == 0, r.stderr
    assert load_checkpoint(tmp_path / "v.pt")["ppo"]["version"] == versions[-1]
    r = cluster.cli("pull", "--router", cluster.endpoint, "--run", RUN, "--version", "999999", "--out",
                    str(tmp_path / "x.pt"))
    assert r.returncode != 0 and "no checkpoint of version 999999" in r.stderr
    r = cluster.cli("pull", "--router", cluster.endpoint, "--run", RUN, "--best-val", "--out", str(tmp_path / "bv.pt"))
    assert r.returncode != 0 and "no validated checkpoint yet" in r.stderr  # the tiny run does not validate
    r = cluster.cli("eval", "--checkpoint", str(out), "--tracks", "splits", "--runs", "2", "--steps", "30",
                    "--json", "-", timeout=120)
    assert r.returncode == 0, r.stderr
    assert "success_rate" in r.stdout


INJECT = textwrap.dedent("""
    import sys, time, numpy as np, torch, zenoh
    from agileflight.cluster import wire as M
    from agileflight.rl.ppo import Rollout
    from services.common import open_session, Keys, query, BLOCK
    endpoint, run, learner_life, version, worker = sys.argv[1:6]
    version = int(version)
    k = Keys(run)
    s = open_session("client", endpoint, wait_s=10)
    def rollout(v=version, T=20, N=2, D=40, obs_dtype=torch.float32, nan=False, A=4):
        obs = torch.zeros(T, N, D, dtype=obs_dtype)
        if nan:
            obs[3, 1, 7] = float("nan")
        z = torch.zeros(T, N, dtype=torch.bool)
        return Rollout(obs, torch.zeros(T, N, A), torch.zeros(T, N), torch.zeros(T, N), z, z.clone(),
                       torch.zeros(N, D), torch.zeros(0, dtype=torch.long), torch.zeros(0, dtype=torch.long),
                       torch.zeros(0, D), v)
    def enc(r, life=learner_life):
        return M.encode_rollout(r, "intruder", 0, life, list(range(900, 900 + r.obs.shape[1])), [0] * r.obs.shape[1])
    bad = {
        "garbage": b"\\x00\\xffnot msgpack at all",
        "schema": M.encode_hello("intruder", 4),
        "shape": enc(rollout(D=39)),
        "dtype": enc(rollout(obs_dtype=torch.float64)),
        "nonfinite": enc(rollout(nan=True)),
        "size": b"\\x00" * (3 << 20),
        "version": enc(rollout(v=version + 10 ** 6)),
        "stale": enc(rollout(v=0)),
        "other_life": enc(rollout(), life="an-old-learner"),  # the drop kind of another learner life's samples
    }
    for name, data in bad.items():
        s.put(k.rollouts("intruder"), data, congestion_control=BLOCK)
    s.put(k.returns("intruder"), b"garbage", congestion_control=BLOCK)
    s.put(k.returns("intruder"), M.encode_returns("intruder", 0, 0, [0], [0], [float("nan")]), congestion_control=BLOCK)
    query(s, k.tasks_assign("intruder"), payload=b"\\xc1 not a hello", timeout=5)
    s.put(k.weights, b"garbage weights", congestion_control=BLOCK)
    s.put(k.assign(worker), b"garbage assignment", congestion_control=BLOCK)
    time.sleep(1.0)
    s.close()
    print("injected", len(bad))
""")


def test_bad_messages_are_dropped_and_counted(cluster):
    s = cluster.status()
    assert s is not None
    v0 = s["learner"]["version"]
    life = s["learner"]["learner_life"]
    r = subprocess.run([sys.executable, "-c", INJECT, cluster.endpoint, RUN, life, str(v0), "w0"],
                       cwd=ROOT, env=child_env(), capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr

    def counted(s):
        L, T = s["learner"] or {}, s["task_manager"] or {}
        inv = L.get("invalid", {})
        ok = all(inv.get(k, 0) >= 1 for k in ("garbage", "schema", "shape", "dtype", "nonfinite", "size", "version"))
        ok = ok and L.get("dropped", {}).get("stale", 0) >= 1 and L.get("dropped", {}).get("other_life", 0) >= 1
        ok = ok and sum(T.get("invalid", {}).values()) >= 2  # garbage returns, bad hello
        ok = ok and sum(w["dropped"] for w in s["workers"]) >= 3  # garbage weights (both), garbage assignment
        return ok
    s = cluster.wait_status("the bad messages to be counted", counted, timeout=60)
    assert s["task_manager"]["invalid"].get("garbage", 0) >= 1
    # nothing went down, and training goes on
    assert all(cluster.alive(n) for n in ("router", "learner", "task-manager", "w0", "w1"))
    cluster.wait_version(v0 + 3)
    assert "intruder" not in {w["id"] for w in cluster.status()["workers"]}


def test_worker_sigkill_frees_its_slots_and_training_goes_on(cluster):
    s = cluster.status()
    w0_slots = next(w["slots"] for w in s["workers"] if w["id"] == "w0")
    t0 = time.monotonic()
    cluster.kill("w0")
    s = cluster.wait_status("w0's slots to be freed",
                            lambda s: "w0" not in s["task_manager"]["workers"]
                            and set(w0_slots) <= set(s["task_manager"]["unowned_slots"]), timeout=30)
    freed_after = time.monotonic() - t0
    assert freed_after < 15, freed_after  # within the lease (1 s) plus polling
    v = cluster.version()
    cluster.wait_version(v + 3, timeout=60)  # w1 alone keeps training going
    cluster.worker("w2")
    s = cluster.wait_status("w2 to get the freed slots",
                            lambda s: sorted(s["task_manager"]["workers"].get("w2", {}).get("slots", [])) == sorted(w0_slots),
                            timeout=60)
    assert sorted(w["id"] for w in s["workers"]) == ["w1", "w2"]
    v = cluster.version()
    cluster.wait_version(v + 2, timeout=60)


def test_task_manager_restart_keeps_assignments_and_filters(cluster):
    before = cluster.status()["task_manager"]
    cluster.kill("task-manager")
    saved = json.loads((cluster.run_dir / "task_manager.json").read_text())
    assert {w: sorted(s) for w, s in saved["workers"].items()} == \
           {w: sorted(d["slots"]) for w, d in before["workers"].items()}
    saved_slots = {i: d for i, d in enumerate(saved["tasks"]["slots"]) if d is not None}
    cluster.task_manager("task-manager-2")
    s = cluster.wait_status("the restarted task manager", lambda s: (s["task_manager"] or {}).get("resumed"), timeout=60)
    T = s["task_manager"]
    assert {w: sorted(d["slots"]) for w, d in T["workers"].items()} == {w: sorted(sl) for w, sl in saved["workers"].items()}
    assert T["switches"] >= saved["tasks"]["switches"] and T["tasks_seen"] >= saved["tasks"]["tasks_seen"]
    for d in T["slots"]:
        old = saved_slots[d["slot"]]
        assert d["task_id"] >= old["task_id"]
        if d["task_id"] == old["task_id"]:  # same task: its flatness filter went on from the saved one
            assert d["length"] >= old["rule"]["length"]
    assert any(d["length"] > 0 for d in T["slots"])
    v = cluster.version()
    cluster.wait_version(v + 2, timeout=60)
    lines = (cluster.run_dir / "tasks.jsonl").read_text().splitlines()
    assert any(json.loads(x)["event"] == "switch" for x in lines)


def test_learner_restart_resumes_version_steps_optimizer_normalizer(cluster):
    from agileflight.rl.checkpoint import load_checkpoint

    cluster.kill("learner")
    latest = cluster.run_dir / "checkpoints" / "latest.pt"
    ck = load_checkpoint(latest)
    version, steps = ck["ppo"]["version"], ck["env_steps"]
    opt_step = max(float(v["step"]) for v in ck["ppo"]["optimizer"]["state"].values())
    norm_count = ck["ppo"]["norm"]["count"]
    cluster.learner("learner-2")
    s = cluster.wait_status("the restarted learner to go on",
                            lambda s: (s["learner"] or {}).get("version", -1) >= version + 3, timeout=90)
    L = s["learner"]
    assert L["resumed_from"] and L["env_steps"] >= steps + 3 * 80
    ck2 = load_checkpoint(latest)
    assert ck2["ppo"]["version"] > version and ck2["env_steps"] > steps
    assert max(float(v["step"]) for v in ck2["ppo"]["optimizer"]["state"].values()) > opt_step
    assert ck2["ppo"]["norm"]["count"] > norm_count
    # the workers took the new learner's weights (a new learner life) and deliver to it
    assert all(w["accepted"] >= 1 for w in s["workers"] if w["alive"])
    # the new learner's first update continued the checkpoint's version and env-step count
    lines = [json.loads(x) for x in (cluster.run_dir / "metrics.jsonl").read_text().splitlines()]
    first = next(x for x in lines if x["learner_life"] == L["learner_life"])  # the new learner life's lines
    assert first["version"] == version + 1 and first["env_steps"] > steps


def test_a_paced_worker_emulates_a_machine_of_fixed_speed(cluster):
    """`--pace-s S` (bench cluster --worker-pace): a rollout is put S seconds after its
    collection began, what the emulated machine waited is in the worker's timing."""
    pace = 2.0
    cluster.start("paced", "services.worker", "--router", cluster.endpoint, "--id", "paced", "--lease-ms", "1000",
                  "--pace-s", str(pace))
    try:
        def paced_timing(s):
            w = next((w for w in s["workers"] if w["id"] == "paced"), None)
            return w is not None and w["accepted"] >= 2 and "pace_wait_s" in w["timing"]
        s = cluster.wait_status("two rollouts of the paced worker", paced_timing, timeout=90)
        timing = next(w for w in s["workers"] if w["id"] == "paced")["timing"]
        assert timing["pace_overruns"] == 0 and 0 < timing["pace_wait_s"] < pace
        assert timing["collect_s"] + timing["pace_wait_s"] == pytest.approx(pace, abs=1e-6)
    finally:
        cluster.kill("paced")
    bad = subprocess.run([sys.executable, "-m", "services.worker", "--router", cluster.endpoint, "--pace-s", "-1"],
                         cwd=ROOT, env=child_env(), capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "--pace-s -1.0: must be >= 0" in bad.stderr
