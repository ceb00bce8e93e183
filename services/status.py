"""`agileflight status`: what a running cluster says about itself.

Asks the learner (`agileflight/R/learner/status`), the task manager (`.../tasks/status`) and
the liveliness tokens (`.../alive/**`), and shows them in a rich view (`--watch`: live,
refreshed) or as JSON (`--json`: {run, router, learner, task_manager, workers}). Exits 1 with
a message when no router or no service of the run answers.
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from agileflight.cluster.config import DEFAULT_ROUTER
from services.common import Keys, local_router, open_session, query

EXIT_NO_CLUSTER = 1
DESCRIPTION = "Learner, task manager and workers of a running cluster. Exit 1 when none answers."


def add_query_arguments(p) -> None:
    """The arguments of the commands that ask a running cluster (status, pull)."""
    p.add_argument("--router", default=None, help="router endpoint (default: that of the run `make up` started "
                   f"here, else {DEFAULT_ROUTER})")
    p.add_argument("--run", help="run name (default: the only run answering, else runs/.current)")
    p.add_argument("--runs-dir", default="runs", help="where runs live (default: runs)")
    p.add_argument("--timeout", type=float, default=3.0, help="seconds to wait for answers (default: 3)")
    p.add_argument("--zenoh-config", default="", help="json5 with more Zenoh settings (TLS, auth): see deploy/")


def add_arguments(p) -> None:
    add_query_arguments(p)
    p.add_argument("--watch", action="store_true", help="keep refreshing (Ctrl-C stops)")
    p.add_argument("--interval", type=float, default=2.0, help="seconds between refreshes with --watch")
    p.add_argument("--json", action="store_true", help="print one JSON document")


def discover_runs(session, timeout: float) -> list[str]:
    runs = set()
    for sel in ("agileflight/*/learner/status", "agileflight/*/tasks/status"):
        for key, _, ok in query(session, sel, timeout=timeout):
            if ok:
                runs.add(Keys.run_of(key))
    return sorted(runs)


def pick_run(session, run: str | None, runs_dir: str, timeout: float) -> str:
    """--run, else the only run answering, else runs/.current among those answering."""
    if run:
        return run
    runs = discover_runs(session, timeout)
    if len(runs) == 1:
        return runs[0]
    if not runs:
        raise LookupError("no agileflight run answered")
    current = Path(runs_dir) / ".current"
    if current.exists() and current.read_text().strip() in runs:
        return current.read_text().strip()
    raise LookupError(f"several runs answer ({', '.join(runs)}): pass --run")


def open_run(args, hint: str = ""):
    """(session, run) for --router (default: the run `make up` started here, else loopback),
    --run (or the run that answers), --zenoh-config and --timeout; None, after saying why on
    stderr, when no cluster answers. `hint` ends the message."""
    if args.router is None:
        args.router = local_router(args.runs_dir)[0]
    try:
        session = open_session("client", args.router, config_file=args.zenoh_config, wait_s=args.timeout)
    except ConnectionError as e:
        print(f"error: no cluster: {e}{hint}", file=sys.stderr)
        return None
    try:
        return session, pick_run(session, args.run, args.runs_dir, args.timeout)
    except LookupError as e:
        session.close()
        print(f"error: no cluster: {e} at {args.router}{hint}", file=sys.stderr)
        return None


def snapshot(session, run: str, router: str, timeout: float = 3.0) -> dict:
    from agileflight.cluster import wire

    keys = Keys(run)
    out = {"run": run, "router": router, "time": time.time(), "learner": None, "task_manager": None, "workers": []}
    for name, key, schema in (("learner", keys.learner_status, "learner_status/1"),
                              ("task_manager", keys.tasks_status, "tm_status/1")):
        for _, data, ok in query(session, key, timeout=timeout):
            if ok:
                try:
                    out[name] = wire.decode_status(data, schema)
                except wire.MessageError as e:
                    out[f"{name}_error"] = str(e)
    alive: dict[str, list[str]] = {}
    for r in session.liveliness().get(keys.alive_all, timeout=timeout):
        if r.ok is not None:
            parts = str(r.ok.key_expr).split("/")
            if len(parts) >= 5:
                alive.setdefault(parts[3], []).append(parts[4])
    out["alive"] = {k: sorted(v) for k, v in alive.items()}
    tm_workers = (out["task_manager"] or {}).get("workers", {})
    l_workers = (out["learner"] or {}).get("workers", {})
    ids = sorted(set(alive.get("worker", [])) | set(tm_workers))
    for worker in ids:
        t, l = tm_workers.get(worker, {}), l_workers.get(worker, {})
        out["workers"].append({
            "id": worker, "alive": worker in alive.get("worker", []), "slots": t.get("slots", []),
            "rollouts": l.get("rollouts", 0), "accepted": l.get("accepted", 0),
            "last_rollout_s": l.get("last_seen_s"), "timing": l.get("timing", {}),
            "episodes": t.get("episodes", {}), "dropped": (t.get("stats") or {}).get("dropped", 0),
        })
    return out


# ------------------------------------------------------------------------------ rendering
def _f(v, fmt="{:.3g}", none="-"):
    return none if v is None else fmt.format(v)


def render(s: dict):
    from rich.console import Group
    from rich.panel import Panel
    from rich.table import Table

    parts = []
    L = s.get("learner")
    if L:
        t = Table.grid(padding=(0, 2))
        t.add_column(style="bold")
        t.add_column()
        t.add_column(style="bold")
        t.add_column()
        ck = L.get("checkpoint") or {}
        age = f"{time.time() - ck['time']:.0f} s ago" if ck.get("time") else "-"
        t.add_row("version", str(L["version"]), "env steps", f"{L['env_steps']:,} / {L['total_env_steps']:,}"
                  + ("  [green]finished[/]" if L.get("finished") else ""))
        t.add_row("steps/s", f"{L['env_steps_per_s']:,.0f}", "max policy lag", str(L.get("max_policy_lag")))
        # a new id means the learner restarted: rollouts acted with the old one's weights are dropped
        t.add_row("learner life", str(L.get("learner_life", "-")), "", "")
        lo = L.get("losses") or {}
        t.add_row("policy loss", _f(lo.get("policy_loss")), "value loss", _f(lo.get("value_loss")))
        t.add_row("approx KL", _f(lo.get("approx_kl")), "lr / action std", f"{_f(lo.get('lr'))} / {_f(lo.get('action_std'))}")
        ep = L.get("episodes") or {}
        t.add_row("episodes", f"{ep.get('episodes', 0)} (return {_f(ep.get('ep_return'))}, success {_f(ep.get('success_rate'))})",
                  "lap best", _f(ep.get("lap_time_best"), "{:.2f} s"))
        t.add_row("checkpoint", f"v{ck.get('version', '-')} ({age})",
                  "best", f"v{ck.get('best_version')} ({_f(ck.get('best_metric'))})" if ck.get("best_version") is not None else "-")
        hist = L.get("lag_histogram") or {}
        t.add_row("policy lag", "  ".join(f"{k}:{v}" for k, v in hist.items()) or "-",
                  "latency", f"{_f((L.get('latency_ms') or {}).get('median'), '{:.1f}')} ms median")
        dropped = {**(L.get("dropped") or {}), **{f"invalid:{k}": v for k, v in (L.get("invalid") or {}).items()}}
        b = L.get("batch") or {}
        t.add_row("dropped", ", ".join(f"{k} {v}" for k, v in dropped.items() if v) or "none",
                  "batch", f"{b.get('rollouts', 0)} rollouts, waiting for {len(b.get('waiting_for', []))}")
        parts.append(Panel(t, title="learner", border_style="cyan"))
    else:
        parts.append(Panel("[red]no answer[/]", title="learner"))
    T = s.get("task_manager")
    if T:
        t = Table.grid(padding=(0, 2))
        for _ in range(4):
            t.add_column()
        ps = T.get("p_switch") or {}
        t.add_row("[bold]slots", f"{T['num_slots']} ({len(T.get('unowned_slots', []))} unowned)",
                  "[bold]tracks generated", str(T.get("tracks_generated")))
        t.add_row("[bold]switches", str(T["switches"]), "[bold]tasks seen", str(T.get("tasks_seen")))
        t.add_row("[bold]p_switch", f"mean {_f(ps.get('mean'))}, max {_f(ps.get('max'))}",
                  "[bold]stale / invalid", f"{T.get('stale_returns', 0)} / {sum((T.get('invalid') or {}).values())}")
        rp = T.get("replay")
        if rp:  # failed-track replay on
            t.add_row("[bold]replay buffer", f"{rp['size']} tracks, {_f(rp.get('crash_rate_mean'))} crashes/1000 steps",
                      "[bold]replayed / dropped", f"{rp['replayed']} / {rp['dropped']}")
        slots = sorted(T.get("slots", []), key=lambda slot: -(slot.get("p_switch") or 0.0))[:12]
        slot_table = Table("slot", "worker", "track", "iter on it", "p_switch", "trend", "last return", box=None,
                           pad_edge=False)
        for slot in slots:
            slot_table.add_row(str(slot["slot"]), (slot.get("worker") or "-")[-24:], str(slot.get("track"))[:28],
                               str(slot.get("length")), _f(slot.get("p_switch")), _f(slot.get("trend")),
                               _f(slot.get("last_return")))
        parts.append(Panel(Group(t, slot_table), title=f"task manager (top {len(slots)} slots by p_switch)", border_style="magenta"))
    else:
        parts.append(Panel("[red]no answer[/]", title="task manager"))
    wt = Table("worker", "alive", "slots", "rollouts", "accepted", "collect s", "wait s", "last rollout", box=None)
    for worker in s.get("workers", []):
        tm = worker.get("timing") or {}
        wt.add_row(worker["id"], "[green]yes[/]" if worker["alive"] else "[red]no[/]", str(len(worker["slots"])),
                   str(worker["rollouts"]), str(worker["accepted"]), _f(tm.get("collect_s"), "{:.2f}"),
                   _f(tm.get("wait_s"), "{:.2f}"), _f(worker.get("last_rollout_s"), "{:.1f} s ago"))
    alive = sum(worker["alive"] for worker in s.get("workers", []))
    parts.append(Panel(wt, title=f"workers ({alive} alive)", border_style="green"))
    return Panel(Group(*parts), title=f"agileflight run [bold]{s['run']}[/] at {s['router']}", border_style="white")


def run(args) -> int:
    opened = open_run(args, " (start one with `make up`, or pass --router)")
    if opened is None:
        return EXIT_NO_CLUSTER
    session, run_name = opened
    router = args.router
    try:
        s = snapshot(session, run_name, router, args.timeout)
        if s["learner"] is None and s["task_manager"] is None:
            print(f"error: no cluster: neither the learner nor the task manager of run {run_name} answered at {router}",
                  file=sys.stderr)
            return EXIT_NO_CLUSTER
        if args.json:
            print(json.dumps(s))
            return 0
        from rich.console import Console
        from rich.live import Live

        console = Console()
        if not args.watch:
            console.print(render(s))
            return 0
        try:
            with Live(render(s), console=console, refresh_per_second=4, screen=False) as live:
                while True:
                    time.sleep(args.interval)
                    s = snapshot(session, run_name, router, args.timeout)
                    live.update(render(s))
        except KeyboardInterrupt:
            return 0
    finally:
        session.close()


def main(argv: list[str] | None = None, prog: str = "python -m services.status") -> int:
    from services.common import service_main

    return service_main("services.status", DESCRIPTION, add_arguments, run, argv, prog)


if __name__ == "__main__":
    sys.exit(main())
