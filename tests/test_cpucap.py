"""services/cpucap.py: a capped busy loop uses about its share of a core; close() leaves no
group behind. Tests that need cgroups skip with available()'s reason where caps cannot work
(not root, no cpu controller, read-only)."""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import pytest

from services import cpucap
from services.cpucap import CapError, CpuCap

REASON = cpucap.available()
needs_caps = pytest.mark.skipif(REASON is not None, reason=REASON or "")


def cpu_seconds(pid: int) -> float:
    """utime + stime of `pid` from /proc/<pid>/stat (the fields after the command's closing paren)."""
    fields = open(f"/proc/{pid}/stat").read().rpartition(")")[2].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@pytest.fixture
def busy():
    """A busy-loop Python process that ends itself after 30 s at most; killed after the test."""
    p = subprocess.Popen([sys.executable, "-c", "import time\nend = time.time() + 30\nwhile time.time() < end: pass"])
    try:
        yield p
    finally:
        p.kill()
        p.wait(timeout=10)


@needs_caps
def test_a_running_process_with_a_real_time_thread_can_be_capped():
    """Zenoh's shared-memory watchdog threads run SCHED_FIFO; a v1 group without a real-time
    budget refused such a process with EINVAL once it ran."""
    code = ("import os, threading, time\n"
            "def rt():\n"
            "    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))\n"
            "    print('rt', flush=True)\n"
            "    time.sleep(30)\n"
            "threading.Thread(target=rt, daemon=True).start()\n"
            "time.sleep(30)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "rt"  # the thread is real-time now
        with CpuCap(0.1) as cap:
            cap.add(p.pid)
            assert p.pid in cap.pids()
    finally:
        p.kill()
        p.wait(timeout=10)


@pytest.mark.parametrize("fraction", [0, -0.5, float("nan")])
def test_a_bad_fraction_is_a_value_error_naming_it(fraction):
    with pytest.raises(ValueError, match="fraction"):
        CpuCap(fraction)


@pytest.mark.parametrize("fraction, period_us, bad", [(0.1, 999, "period_us"), (0.1, 1_000_001, "period_us"),
                                                       (0.1, 5_000, "fraction"), (0.5, 10_000.0, "period_us")])
def test_a_period_the_kernel_would_refuse_is_a_value_error_naming_it(fraction, period_us, bad):
    with pytest.raises(ValueError, match=bad):
        CpuCap(fraction, period_us)
    assert cpucap.check(0.1, 10_000) == 1_000 and cpucap.check(0.25) == 25_000


@needs_caps
def test_the_group_gets_the_quota_and_period_asked_for():
    with CpuCap(0.1, period_us=10_000) as cap:
        if cap.version == "v2":
            assert (cap.path / "cpu.max").read_text().split() == ["1000", "10000"]
        else:
            assert (cap.path / "cpu.cfs_quota_us").read_text().strip() == "1000"
            assert (cap.path / "cpu.cfs_period_us").read_text().strip() == "10000"


@needs_caps
def test_a_capped_busy_loop_uses_about_its_share(busy):
    with CpuCap(0.2) as cap:
        cap.add(busy.pid)
        assert busy.pid in cap.pids()
        time.sleep(0.2)  # let the quota take hold from a period's start
        c0, t0 = cpu_seconds(busy.pid), time.monotonic()
        time.sleep(1.5)
        used = (cpu_seconds(busy.pid) - c0) / (time.monotonic() - t0)
        assert busy.poll() is None
    # 0.2 asked; generous, for the period's granularity (the machine may be loaded, so no lower bound but > 0)
    assert 0 < used <= 0.35, used
    # closed with the process still running: it is back in the parent group, the group is gone
    assert not cap.path.exists()
    assert busy.pid in [int(x) for x in (cap.parent / "cgroup.procs").read_text().split()]


@needs_caps
def test_close_removes_the_group_and_is_harmless_twice():
    cap = CpuCap(0.5)
    assert cap.path.is_dir()
    cap.close()
    assert not cap.path.exists()
    cap.close()


@needs_caps
def test_closing_a_vanished_group_is_no_error():
    cap = CpuCap(0.5)
    os.rmdir(cap.path)
    cap.close()


@needs_caps
def test_an_error_names_the_file():
    with CpuCap(0.5) as cap:
        with pytest.raises(CapError, match="cgroup.procs"):
            cap.add(2 ** 22 + 1)  # above the largest pid Linux hands out


def test_bench_cluster_checks_its_cap_and_worker_counts():
    """The benchmark's --worker-cpu and --workers checks, without starting anything."""
    from services import bench_cluster

    assert bench_cluster.fraction("0.15") == 0.15
    with pytest.raises(argparse.ArgumentTypeError, match="share of one core"):
        bench_cluster.fraction("0")
    bench_cluster.check_workers([1, 2, 4, 8], 64)
    with pytest.raises(ValueError, match="num_envs=64.*3"):
        bench_cluster.check_workers([1, 3], 64)
    with pytest.raises(ValueError, match="0"):
        bench_cluster.check_workers([0], 64)
    # a quota below the kernel's shortest for the period asked for stops the benchmark before it starts anything
    with pytest.raises(SystemExit, match="--cpu-period-ms 5: fraction must be at least 0.2"):
        bench_cluster.main(["--worker-cpu", "0.1", "--cpu-period-ms", "5", "--workers", "1", "--no-inprocess"])
    # the two emulations of worker machines exclude each other, and a pace is a duration
    with pytest.raises(SystemExit, match="--worker-pace and --worker-cpu"):
        bench_cluster.main(["--worker-cpu", "0.1", "--worker-pace", "5", "--workers", "1", "--no-inprocess"])
    with pytest.raises(SystemExit, match="--worker-pace -1.0: must be >= 0"):
        bench_cluster.main(["--worker-pace", "-1", "--workers", "1", "--no-inprocess"])


def test_bench_cluster_learner_env_items():
    from services import bench_cluster

    assert bench_cluster.key_values(["OMP_WAIT_POLICY=ACTIVE", "GOMP_SPINCOUNT=100000", "X="]) == \
        {"OMP_WAIT_POLICY": "ACTIVE", "GOMP_SPINCOUNT": "100000", "X": ""}
    for bad in ("NOEQUALS", "=1"):
        with pytest.raises(ValueError, match="KEY=VALUE"):
            bench_cluster.key_values([bad])


def test_bench_cluster_ideal_and_efficiency():
    from services import bench_cluster

    rows = [{"mode": "cluster", "workers": w, "max_policy_lag": lag, "learner_threads_arg": 0, "env_steps_per_s": r}
            for w, lag, r in [(1, 0, 100.0), (4, 0, 300.0), (2, 1, 150.0)]]
    bench_cluster.add_ideal(rows)
    assert rows[1]["ideal_env_steps_per_s"] == 400.0 and rows[1]["efficiency"] == 0.75
    assert rows[0]["efficiency"] == 1.0
    assert rows[2]["ideal_env_steps_per_s"] is None and rows[2]["efficiency"] is None  # no 1-worker lag-1 row


@needs_caps
def test_a_group_left_by_a_killed_process_is_removed_when_the_next_cap_is_made():
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait(timeout=30)
    with CpuCap(0.5) as cap:
        stale = cap.parent / f"agileflight-{dead.pid}-0"
        stale.mkdir()  # as a SIGKILLed benchmark leaves its groups
        mine = cap.parent / f"agileflight-{os.getpid()}-999"
        mine.mkdir()  # this process's own: left alone
        try:
            with CpuCap(0.5):
                assert not stale.exists() and mine.exists() and cap.path.exists()
        finally:
            for d in (stale, mine):
                if d.exists():
                    d.rmdir()
