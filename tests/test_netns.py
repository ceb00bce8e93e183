"""Several machines, emulated with Linux network namespaces (services/netns.py).

The router, the learner and the task manager run on one machine (namespace `hub`,
10.77.0.1), workers on two others (`a`, 10.77.0.11, and `b`, 10.77.0.12), joined by veth
pairs to a bridge in the hub: every process is a fresh one started in its namespace with
`ip netns exec`, and they meet only over those links (tests/configs/cluster_tiny.yaml, lease
1 s). The test shows that workers on other machines join and training advances; that when
machine a's cable is cut for longer than the lease its slots are freed, training goes on with
machine b, and a worker that joins on machine b takes the freed slots over (the task manager
hands a gone worker's slots to the next worker that joins; it does not grow a running
worker's share); and that when the cable is back the worker of machine a rejoins and training
goes on with all three. Skipped, saying why, where namespaces cannot be made (not root).
Every process gets bounded waits and is killed in teardown, and the namespaces and links are
deleted whatever happens.
"""
from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest

from procs import CLUSTER_CONFIG as CONFIG, CLUSTER_RUN as RUN, ROOT, child_env, wait_for
from services.processes import stop_processes

pytestmark = pytest.mark.slow

LEASE_S = 1.0  # cluster_tiny.yaml's cluster.lease_ms
PORT = 7447  # the router's port on the hub's own address: nothing else listens in a fresh namespace


class Net:
    def __init__(self, base) -> None:
        from services.netns import Machines

        self.machines = Machines(["hub", "a", "b"])
        self.base = base
        self.logs = base / "logs"
        self.logs.mkdir(parents=True, exist_ok=True)
        self.runs = base / "runs"
        self.run_dir = self.runs / RUN
        self.router = f"tcp/{self.machines.address('hub')}:{PORT}"
        self.procs: dict[str, subprocess.Popen] = {}
        self.agent = None

    def start(self, machine: str, name: str, module: str, *args: str) -> subprocess.Popen:
        log = open(self.logs / f"{name}.log", "ab")
        p = subprocess.Popen([*self.machines.exec_prefix(machine), sys.executable, "-m", module, *args],
                             stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT, env=child_env(), cwd=ROOT)
        log.close()
        self.procs[name] = p
        return p

    def worker(self, machine: str, ident: str) -> None:
        self.start(machine, ident, "services.worker", "--router", self.router, "--run", RUN, "--id", ident,
                   "--lease-ms", str(int(LEASE_S * 1000)))

    def tail(self, n: int = 12) -> str:
        out = []
        for f in sorted(self.logs.glob("*.log")):
            out.append(f"--- {f.name}\n" + "\n".join(f.read_text(errors="replace").splitlines()[-n:]))
        return "\n".join(out)

    def status(self) -> dict:
        s = self.agent.request({"op": "status"}, timeout=60)
        assert s.get("ok"), s
        return s

    def wait(self, what: str, pred, timeout: float = 90.0) -> dict:
        def fn():
            s = self.status()
            return s if pred(s) else None
        return wait_for(what, fn, self.tail, timeout, every=0.5)

    def metrics(self) -> list[dict]:
        f = self.run_dir / "metrics.jsonl"
        out = []
        for line in (f.read_text().splitlines() if f.exists() else []):
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                pass
        return out

    def close(self) -> None:
        try:
            if self.agent is not None:
                self.agent.close()
        finally:
            try:
                for name in ("a", "b"):  # a cut cable would leave a worker unable to say goodbye
                    try:
                        self.machines.set_link(name, True)
                    except subprocess.CalledProcessError:
                        pass
                stop_processes([p for n, p in self.procs.items() if n.startswith("w")], grace_s=15.0)
                stop_processes([p for n, p in self.procs.items() if not n.startswith("w")], grace_s=15.0)
            finally:
                problems = self.machines.destroy()
                assert not problems, problems


@pytest.fixture
def net(tmp_path):
    from services.netns import unavailable

    why = unavailable()
    if why:
        pytest.skip(f"network namespaces cannot be made here: {why}")
    n = Net(tmp_path)
    try:
        n.machines.create()
        yield n
    finally:
        n.close()


def _tm(s: dict) -> dict:
    return s.get("task_manager") or {}


def _slots(s: dict, worker: str) -> list[int]:
    return sorted((_tm(s).get("workers") or {}).get(worker, {}).get("slots", []))


def _alive(s: dict, worker: str) -> bool:
    return worker in (s.get("alive") or {}).get("worker", [])


def _accepted(s: dict, worker: str) -> int:
    return ((s.get("learner") or {}).get("workers") or {}).get(worker, {}).get("accepted", 0)


def test_workers_on_other_machines_train_survive_a_cut_cable_and_rejoin(net):
    from services.bench_chaos import AgentProc

    m = net.machines
    hub = "hub"
    common = ["--config", str(CONFIG), "--router", net.router, "--runs-dir", str(net.runs)]
    net.start(hub, "router", "services.router", "--listen", net.router, "--lease-ms", str(int(LEASE_S * 1000)))
    net.start(hub, "learner", "services.learner", *common)
    net.start(hub, "task-manager", "services.task_manager", *common)
    net.worker("a", "wa")
    net.worker("b", "wb")
    # status is asked from the hub too (a helper with its own session, answering on stdin/stdout)
    net.agent = AgentProc(["--router", net.router, "--run", RUN, "--steps", "20", "--max-bytes", str(2 << 20),
                           "--lease-ms", str(int(LEASE_S * 1000))], net.logs / "status-agent.log", child_env(),
                          prefix=m.exec_prefix(hub))

    # 1. the workers on machines a and b join and training advances
    s = net.wait("both workers to join from their machines",
                 lambda s: len(_slots(s, "wa")) == 4 and len(_slots(s, "wb")) == 4 and _alive(s, "wa")
                 and _alive(s, "wb"), timeout=180)
    v0 = s["learner"]["version"] if s.get("learner") else 0
    s = net.wait("updates fed by both machines",
                 lambda s: (s.get("learner") or {}).get("version", -1) >= v0 + 3 and _accepted(s, "wa") >= 2
                 and _accepted(s, "wb") >= 2, timeout=120)
    assert any(x["workers"] == 2 for x in net.metrics()), "no update had rollouts of both machines"
    wa_slots, wa_accepted = _slots(s, "wa"), _accepted(s, "wa")
    assert set(wa_slots).isdisjoint(_slots(s, "wb"))

    # 2. machine a's cable is cut for longer than the lease: its slots are freed, training goes on
    m.set_link("a", False)
    t_cut = time.monotonic()
    s = net.wait("machine a's worker to be freed", lambda s: bool(_tm(s)) and "wa" not in _tm(s)["workers"], timeout=60)
    freed_after = time.monotonic() - t_cut
    assert freed_after < LEASE_S + 10.0, f"freed after {freed_after:.1f} s, lease {LEASE_S} s"
    assert set(wa_slots) <= set(_tm(s)["unowned_slots"]), _tm(s)["unowned_slots"]
    assert "wa" not in s["learner"]["live_workers"]
    v1 = s["learner"]["version"]
    net.wait("training to go on with machine b alone", lambda s: (s.get("learner") or {}).get("version", -1) >= v1 + 3,
             timeout=90)
    # a worker that joins on machine b takes the freed slots over, with their tracks and task ids
    net.worker("b", "wc")
    s = net.wait("the worker joining on machine b to take machine a's slots",
                 lambda s: _slots(s, "wc") == wa_slots and _alive(s, "wc"), timeout=120)
    assert not _tm(s)["unowned_slots"] and _slots(s, "wb") and "wa" not in _tm(s)["workers"]
    v2 = s["learner"]["version"]
    net.wait("training with wb and wc", lambda s: _accepted(s, "wc") >= 2
             and (s.get("learner") or {}).get("version", -1) >= v2 + 2, timeout=120)
    while time.monotonic() - t_cut < 5 * LEASE_S:  # longer than the lease, whatever the waits took
        time.sleep(0.5)
    assert net.procs["wa"].poll() is None, "the cut-off worker exited"

    # 3. the cable is back: machine a's worker rejoins (new slots: its old ones are taken) and delivers
    m.set_link("a", True)
    t_back = time.monotonic()
    s = net.wait("machine a's worker to rejoin", lambda s: len(_slots(s, "wa")) == 4 and _alive(s, "wa")
                 and _accepted(s, "wa") > wa_accepted, timeout=180)
    rejoined_after = time.monotonic() - t_back
    owned = [x for w in ("wa", "wb", "wc") for x in _slots(s, w)]
    assert len(owned) == len(set(owned)) == 12 and not _tm(s)["unowned_slots"], _tm(s)["workers"]
    v3 = s["learner"]["version"]
    net.wait("training to go on with all three workers",
             lambda s: (s.get("learner") or {}).get("version", -1) >= v3 + 3, timeout=120)
    assert any(x["workers"] == 3 for x in net.metrics()[-20:]), "no update had rollouts of all three workers"
    for name, p in net.procs.items():
        assert p.poll() is None, f"{name} exited (rc {p.returncode})\n{net.tail()}"
    print(f"freed {freed_after:.1f} s after the cut, rejoined {rejoined_after:.1f} s after the cable was back")
