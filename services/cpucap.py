"""A CPU cap on processes with Linux cgroups, so that a process runs as if it had a fraction
of a core to itself (`agileflight bench cluster --worker-cpu` emulates worker machines).

    with CpuCap(0.15) as cap:   # 15 % of one core, shared by everything in the group
        cap.add(proc.pid)       # all its threads; children it starts later inherit the group

cgroups v2 (unified, /sys/fs/cgroup/cgroup.controllers exists): cpu.max "QUOTA PERIOD".
cgroups v1: the cpu controller's cpu.cfs_quota_us and cpu.cfs_period_us. Either way the group
is a new child, agileflight-<pid>-<n>, of this process's own cgroup; close() moves what is
left in it back there and removes it. Groups that a killed process left behind (its pid gone,
no process in them) are removed when the next cap is made: on v1 they would hold on to the
parent's real-time budget, and new groups could then take no Zenoh process. Needs root (or a
delegated cgroup): available() says whether caps work here and, if not, why. Nothing here imports more than the standard library.
"""
from __future__ import annotations

import errno
import itertools
import os
import time
from pathlib import Path

PERIOD_US = 100_000  # the kernel's default CFS period
MIN_QUOTA_US = 1_000  # the kernel refuses shorter quotas (EINVAL)
MIN_PERIOD_US, MAX_PERIOD_US = 1_000, 1_000_000  # and periods outside these
ROOT = Path("/sys/fs/cgroup")
_COUNTER = itertools.count()


class CapError(OSError):
    """A cgroup file or directory that could not be read or written; the message names it."""

    def __init__(self, message: str, code: int | None = None):
        super().__init__(message)
        self.errno = code


def _write(path: Path, text: str) -> None:
    # one write(2) per value: cgroup files take one value per write
    try:
        fd = os.open(path, os.O_WRONLY)
        try:
            os.write(fd, text.encode())
        finally:
            os.close(fd)
    except OSError as e:
        raise CapError(f"cannot write {text!r} to {path}: {e.strerror}", e.errno) from e


def _own_cgroup(match) -> str:
    """This process's path in the hierarchy whose /proc/self/cgroup line `match(controllers)` picks."""
    for line in Path("/proc/self/cgroup").read_text().splitlines():
        _, controllers, path = line.split(":", 2)
        if match(controllers.split(",")):
            return path
    return "/"


def _v1_mount() -> tuple[Path, str] | None:
    """(mount point, mounted root) of the v1 hierarchy that has the cpu controller."""
    for line in Path("/proc/self/mountinfo").read_text().splitlines():
        fields, _, tail = line.partition(" - ")
        fstype, _, options = (tail.split() + ["", "", ""])[:3]
        if fstype == "cgroup" and "cpu" in options.split(","):
            parts = fields.split()
            return Path(parts[4]), parts[3]
    return None


def _parent() -> tuple[str, Path]:
    """("v1" or "v2", the cgroup directory new groups go into), or CapError saying why there is none."""
    if (ROOT / "cgroup.controllers").exists():
        own = ROOT / _own_cgroup(lambda c: c == [""]).lstrip("/")
        parent = own if own.is_dir() else ROOT  # a cgroup namespace can hide the path
        controllers = (parent / "cgroup.controllers").read_text().split()
        if "cpu" not in controllers:
            raise CapError(f"no cpu controller in {parent / 'cgroup.controllers'}")
        # children get cpu.max only when the parent delegates cpu to them (left on: others may rely on it)
        if "cpu" not in (parent / "cgroup.subtree_control").read_text().split():
            _write(parent / "cgroup.subtree_control", "+cpu")
        return "v2", parent
    mount = _v1_mount()
    if mount is None:
        raise CapError("no cpu controller: neither cgroups v2 nor a v1 hierarchy with cpu in /proc/self/mountinfo")
    point, mounted = mount
    own = _own_cgroup(lambda c: "cpu" in c)
    if mounted != "/" and (own + "/").startswith(mounted.rstrip("/") + "/"):
        own = own[len(mounted.rstrip("/")):]  # the mount shows a subtree (a container's)
    parent = point / own.lstrip("/")
    return "v1", parent if parent.is_dir() else point


def check(fraction: float, period_us: int = PERIOD_US) -> int:
    """The quota in microseconds for `fraction` of a core per `period_us`, or a ValueError naming
    the value the kernel would refuse."""
    if not fraction > 0:  # also NaN
        raise ValueError(f"fraction must be > 0 (a share of one core), got {fraction!r}")
    if not (isinstance(period_us, int) and MIN_PERIOD_US <= period_us <= MAX_PERIOD_US):
        raise ValueError(f"period_us must be an integer in [{MIN_PERIOD_US}, {MAX_PERIOD_US}] (the kernel's "
                         f"range), got {period_us!r}")
    quota = round(fraction * period_us)
    if quota < MIN_QUOTA_US:
        raise ValueError(f"fraction must be at least {MIN_QUOTA_US / period_us:g} with a period of {period_us} us "
                         f"(the kernel's shortest quota), got {fraction!r}")
    return quota


class CpuCap:
    """A new cgroup whose processes may use `fraction` of one core together (2.0: two cores),
    accounted over periods of `period_us`: a group that has used its quota waits for the next
    period, so a shorter period spreads the same share more evenly (smaller stalls, more often)."""

    def __init__(self, fraction: float, period_us: int = PERIOD_US):
        quota = check(fraction, period_us)
        self.fraction, self.period_us = fraction, period_us
        self.version, self.parent = _parent()
        remove_stale(self.parent)
        self.path = self.parent / f"agileflight-{os.getpid()}-{next(_COUNTER)}"
        try:
            self.path.mkdir()
        except OSError as e:
            raise CapError(f"cannot create {self.path}: {e.strerror}", e.errno) from e
        self._closed = False
        try:
            if self.version == "v2":
                _write(self.path / "cpu.max", f"{quota} {period_us}")
            else:
                _write(self.path / "cpu.cfs_period_us", str(period_us))
                _write(self.path / "cpu.cfs_quota_us", str(quota))
                self._real_time_budget(fraction)
        except BaseException:
            try:
                self.close()
            except OSError:
                pass  # the first error is the one to report
            raise

    def _real_time_budget(self, fraction: float) -> None:
        """v1 only: a new group has no real-time budget (cpu.rt_runtime_us 0), and the kernel
        refuses (EINVAL) to move in a process with a SCHED_FIFO thread, which a Zenoh process
        has once its shared-memory watchdog runs. Give the group the same share of real time;
        where the parent's budget is spent, processes with such threads cannot be capped."""
        rt = self.path / "cpu.rt_runtime_us"
        if not rt.exists():
            return
        try:
            period = int((self.path / "cpu.rt_period_us").read_text())
            _write(rt, str(int(min(1.0, fraction) * 0.9 * period)))
        except (OSError, ValueError, CapError):
            pass

    def add(self, pid: int) -> None:
        """Move process `pid`, all its threads, into the group."""
        try:
            _write(self.path / "cgroup.procs", str(pid))
        except CapError as e:
            if self.version == "v1" and e.errno == errno.EINVAL:
                raise CapError(f"{e}: the group has no real-time budget for the process's SCHED_FIFO threads "
                               f"(cpu.rt_runtime_us; the parent's, in {self.parent}, is spent by its other groups)",
                               e.errno) from e
            raise

    def pids(self) -> list[int]:
        return [int(x) for x in (self.path / "cgroup.procs").read_text().split()]

    def close(self) -> None:
        """Move the processes still in the group back to the parent and remove the group; a
        group that is already gone (or closed) is no error."""
        if self._closed:
            return
        try:
            pids = self.pids()
        except FileNotFoundError:
            self._closed = True
            return
        for pid in pids:
            try:
                _write(self.parent / "cgroup.procs", str(pid))
            except CapError as e:
                if e.errno != errno.ESRCH:  # ESRCH: it exited meanwhile
                    raise
        end = time.monotonic() + 2.0
        while True:
            try:
                os.rmdir(self.path)
            except FileNotFoundError:
                pass
            except OSError as e:
                # EBUSY: an exiting process not yet out of the group
                if e.errno == errno.EBUSY and time.monotonic() < end:
                    time.sleep(0.05)
                    continue
                raise CapError(f"cannot remove {self.path}: {e.strerror}", e.errno) from e
            self._closed = True
            return

    def __enter__(self) -> CpuCap:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"CpuCap({self.fraction!r}, period_us={self.period_us}, {str(self.path)!r})"


def remove_stale(parent: Path) -> list[Path]:
    """Remove the agileflight-<pid>-<n> groups under `parent` whose process is gone and that hold
    no process (a group still in use is left alone); returns what was removed."""
    removed = []
    for d in sorted(parent.glob("agileflight-*-*")):
        try:
            pid = int(d.name.split("-")[1])
        except ValueError:
            continue
        if pid == os.getpid() or _alive(pid):
            continue
        try:
            os.rmdir(d)
        except OSError:
            continue  # processes still in it (EBUSY), or gone meanwhile
        removed.append(d)
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)  # a PermissionError means it exists too
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    return True


def available() -> str | None:
    """None when CpuCap works here, else why not (for callers' errors and tests' skip reasons).
    It tries: creates a capped group and removes it."""
    try:
        CpuCap(0.5).close()
    except (OSError, ValueError) as e:
        hint = "" if os.geteuid() == 0 else "not root; "
        return f"no CPU caps with cgroups here: {hint}{e}"
    return None
