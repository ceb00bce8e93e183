"""Machines emulated with Linux network namespaces: one per machine, joined by a bridge.

    python -m services.netns up [--prefix P] [--machines hub a b] [--subnet 10.77.0]
    python -m services.netns down --prefix P

`Machines(["hub", "a", "b"])` makes a namespace per machine (`<prefix>-hub`, ...), a bridge
in the first one (the hub, where the router lives) and, for every other machine, a veth pair
from the bridge to it. Addresses are the subnet's (10.77.0.0/24 by default): the hub .1, the
others .11, .12, ... Processes go in with `exec_prefix(machine)` (`ip netns exec NAME`, which
execs the command: the process started is the service itself, a fresh one). `set_link`
takes a machine's cable out (`ip link set ... down`) and puts it back (up). `destroy` kills what still runs in
the namespaces, deletes them (their veth ends and the bridge go with them) and any veth left
behind in this namespace. Needs root (CAP_NET_ADMIN); `unavailable()` says why not.

Used by tests/test_netns.py: the router, learner and task manager on one machine, workers on
two others. Nothing here imports Zenoh.
"""
from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(["ip", *args], capture_output=True, text=True, check=check, timeout=30)


def unavailable() -> str | None:
    """Why network namespaces cannot be made here (None: they can)."""
    if shutil.which("ip") is None:
        return "the `ip` command (iproute2) is not installed"
    name = f"afprobe{os.getpid()}"
    try:
        r = _ip("netns", "add", name, check=False)
        if r.returncode != 0:
            return f"`ip netns add` is refused: {r.stderr.strip() or r.returncode}"
        r = _ip("link", "add", f"{name[:9]}x", "type", "veth", "peer", "name", f"{name[:9]}y", check=False)
        if r.returncode != 0:
            return f"`ip link add ... type veth` is refused: {r.stderr.strip() or r.returncode}"
        _ip("link", "del", f"{name[:9]}x", check=False)
        return None
    finally:
        _ip("netns", "del", name, check=False)


class Machines:
    def __init__(self, machines: list[str], subnet: str = "10.77.0", prefix: str | None = None) -> None:
        if len(machines) < 2:
            raise ValueError("at least a hub and one other machine")
        self.prefix = prefix or f"af{os.getpid() % 100000}"
        if len(self.prefix) > 9:
            raise ValueError("prefix: at most 9 characters (interface names have 15)")
        self.machines = list(machines)
        self.hub = self.machines[0]
        self.subnet = subnet
        self.bridge = f"{self.prefix}br"
        self.created: list[str] = []

    # ------------------------------------------------------------------ names
    def ns(self, machine: str) -> str:
        return f"{self.prefix}-{machine}"

    def address(self, machine: str) -> str:
        i = self.machines.index(machine)
        return f"{self.subnet}.{1 if i == 0 else 10 + i}"

    def _veth(self, machine: str) -> tuple[str, str]:
        """(hub end, machine end) of a machine's cable."""
        i = self.machines.index(machine)
        return f"{self.prefix}{i}h", f"{self.prefix}{i}m"

    def exec_prefix(self, machine: str) -> list[str]:
        return ["ip", "netns", "exec", self.ns(machine)]

    # ------------------------------------------------------------------ up, down
    def create(self) -> None:
        hub = self.ns(self.hub)
        for m in self.machines:
            _ip("netns", "add", self.ns(m))
            self.created.append(self.ns(m))
            _ip("-n", self.ns(m), "link", "set", "lo", "up")
        _ip("-n", hub, "link", "add", self.bridge, "type", "bridge")
        _ip("-n", hub, "addr", "add", f"{self.address(self.hub)}/24", "dev", self.bridge)
        _ip("-n", hub, "link", "set", self.bridge, "up")
        for m in self.machines[1:]:
            h, w = self._veth(m)
            _ip("link", "add", h, "type", "veth", "peer", "name", w)
            _ip("link", "set", h, "netns", hub)
            _ip("link", "set", w, "netns", self.ns(m))
            _ip("-n", hub, "link", "set", h, "master", self.bridge)
            _ip("-n", hub, "link", "set", h, "up")
            _ip("-n", self.ns(m), "addr", "add", f"{self.address(m)}/24", "dev", w)
            _ip("-n", self.ns(m), "link", "set", w, "up")

    def set_link(self, machine: str, up: bool, side: str = "hub") -> None:
        """The machine's cable in (up) or out (down). side "hub": the bridge's end goes down, so the
        machine's own interface stays up and what it sends is lost without an error (a switch port
        or a cable cut further away: only the lease notices); "machine": its own interface goes
        down (its routes go, and what it sends fails at once)."""
        h, w = self._veth(machine)
        ns, dev = (self.ns(self.hub), h) if side == "hub" else (self.ns(machine), w)
        _ip("-n", ns, "link", "set", dev, "up" if up else "down")

    def pids(self, machine: str) -> list[int]:
        r = _ip("netns", "pids", self.ns(machine), check=False)
        return [int(x) for x in r.stdout.split() if x.isdigit()]

    def destroy(self) -> list[str]:
        """Kill what runs in the namespaces, delete them and the veths; returns what failed."""
        problems = []
        for m in self.machines:
            for pid in self.pids(m):  # only processes in our own namespaces
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
        for m in self.machines:
            r = _ip("netns", "del", self.ns(m), check=False)
            if r.returncode != 0 and "No such file" not in r.stderr:
                problems.append(f"netns del {self.ns(m)}: {r.stderr.strip()}")
        for m in self.machines[1:]:
            for end in self._veth(m):  # left here if create() failed half-way
                if _ip("link", "show", end, check=False).returncode == 0:
                    _ip("link", "del", end, check=False)
        self.created.clear()
        return problems


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m services.netns", description=__doc__.splitlines()[0])
    p.add_argument("action", choices=("up", "down"))
    p.add_argument("--prefix", default=None, help="namespace and interface prefix (default: af<pid>)")
    p.add_argument("--machines", nargs="+", default=["hub", "a", "b"], help="machine names, the hub first")
    p.add_argument("--subnet", default="10.77.0", help="the first three bytes of a /24 (default: 10.77.0)")
    args = p.parse_args(argv)
    if args.action == "down" and not args.prefix:
        p.error("down needs --prefix")
    m = Machines(args.machines, args.subnet, args.prefix)
    if args.action == "down":
        problems = m.destroy()
        print("\n".join(problems) or f"removed {', '.join(m.ns(x) for x in m.machines)}")
        return 1 if problems else 0
    why = unavailable()
    if why:
        print(f"error: {why}", file=sys.stderr)
        return 1
    m.create()
    for x in m.machines:
        print(f"{m.ns(x)}: {m.address(x)}   (ip netns exec {m.ns(x)} ...)")
    print(f"remove with: python -m services.netns down --prefix {m.prefix} --machines {' '.join(m.machines)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
