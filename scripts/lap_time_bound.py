"""A lower bound on the lap time of a track for a drone model: the minimum-time flying lap
of a point mass with the drone's thrust.

    pip install -e '.[analysis]'     # casadi (IPOPT)
    python scripts/lap_time_bound.py splits [--quad uzh_racing] [--json OUT] [--plot OUT.png] [--through-centres]

The point mass has the drone's mass, its total thrust (4 x thrust_max) pointing in any
direction, gravity and isotropic linear drag (the smallest body coefficient). Solved as a
minimum-time optimal control problem (direct multiple shooting, IPOPT): the lap must cross
each gate's plane in order and in the pass direction with the drone's centre at least its
radius inside the opening, stay inside the track's bounds, and end with the position and
velocity it started with (a flying lap, as lap times are measured from gate 0 to gate 0).
A quadrotor must also turn its thrust vector (body rates, motor lag), so every lap the
simulator can fly is feasible here: no policy on this drone beats this time. It shows how
close to a published lap time the drone can come. With --through-centres the lap must pass
every gate through its centre: the fastest a drone can fly that is drawn to the centres, as
the paper's progress reward (toward the gate's centre) draws it.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agileflight.sim.model import load_quad  # noqa: E402
from agileflight.tracks.geometry import gate_offsets  # noqa: E402
from agileflight.tracks.library import resolve_tracks  # noqa: E402
from agileflight.tracks.track import Track  # noqa: E402

NODES = 40  # per gate-to-gate segment


def point_mass_lap(track: Track, mass: float, thrust: float, radius: float, drag: float,
                   min_normal_speed: float = 1.0, through_centres: bool = False, tilt_rate: float = 0.0) -> dict:
    try:
        import casadi as ca
    except ImportError:
        raise SystemExit("this script needs casadi: pip install -e '.[analysis]'") from None
    g = np.array([0.0, 0.0, 9.81])
    half = track.gate_size / 2 - radius
    if half <= 0:
        raise SystemExit(f"{track.name}: the drone (radius {radius} m) does not fit a {track.gate_size} m gate")
    if through_centres:
        half = 0.0
    lo, hi = track.bounds[:3] + radius, track.bounds[3:] - radius
    G = len(track.positions)
    opti = ca.Opti()
    T = opti.variable(G)  # segment i: gate i -> gate i+1
    P = [opti.variable(3, NODES + 1) for _ in range(G)]
    V = [opti.variable(3, NODES + 1) for _ in range(G)]
    F = [opti.variable(3, NODES) for _ in range(G)]
    for i in range(G):
        dt = T[i] / NODES
        for k in range(NODES):
            acc = F[i][:, k] / mass - g - (drag / mass) * V[i][:, k]
            opti.subject_to(V[i][:, k + 1] == V[i][:, k] + acc * dt)
            opti.subject_to(P[i][:, k + 1] == P[i][:, k] + V[i][:, k] * dt + 0.5 * acc * dt ** 2)
            opti.subject_to(ca.sumsqr(F[i][:, k]) <= thrust ** 2)
        for k in range(NODES + 1):
            opti.subject_to(opti.bounded(lo, P[i][:, k], hi))
        opti.subject_to(opti.bounded(0.02, T[i], 5.0))
        j = (i + 1) % G  # segment i ends where segment j starts: in gate j (j = 0 closes the lap)
        opti.subject_to(P[i][:, NODES] == P[j][:, 0])
        opti.subject_to(V[i][:, NODES] == V[j][:, 0])
        yaw = track.yaws[j]
        normal = ca.DM([math.cos(yaw), math.sin(yaw), 0.0])
        lateral = ca.DM([-math.sin(yaw), math.cos(yaw), 0.0])
        rel = P[j][:, 0] - ca.DM(track.positions[j])
        opti.subject_to(ca.dot(rel, normal) == 0)
        opti.subject_to(opti.bounded(-half, ca.dot(rel, lateral), half))
        opti.subject_to(opti.bounded(-half, rel[2], half))
        opti.subject_to(ca.dot(V[j][:, 0], normal) >= min_normal_speed)
    if tilt_rate > 0:  # the thrust direction turns at most tilt_rate rad/s, node to node
        def norm(f):
            return ca.sqrt(ca.sumsqr(f) + 1e-6)
        for i in range(G):
            j = (i + 1) % G
            cos_step = ca.cos(tilt_rate * T[i] / NODES)
            forces = [F[i][:, k] for k in range(NODES)] + [F[j][:, 0]]
            for a, b in zip(forces[:-1], forces[1:]):
                opti.subject_to(ca.dot(a, b) >= norm(a) * norm(b) * cos_step)
    for i in range(G):  # initial guess: straight lines between gate centres at 10 m/s
        a, b = track.positions[i], track.positions[(i + 1) % G]
        t = max(np.linalg.norm(b - a) / 10.0, 0.1)
        opti.set_initial(T[i], t)
        opti.set_initial(P[i], np.linspace(a, b, NODES + 1).T)
        opti.set_initial(V[i], np.tile(((b - a) / t)[:, None], (1, NODES + 1)))
        opti.set_initial(F[i], np.tile((mass * g)[:, None], (1, NODES)))
    opti.minimize(ca.sum1(T))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "max_iter": 5000, "sb": "yes"})
    sol = opti.solve()
    seg = np.atleast_1d(sol.value(T))
    path = np.concatenate([sol.value(P[i])[:, :-1].T for i in range(G)] + [sol.value(P[0])[:, :1].T])
    speed = [np.linalg.norm(sol.value(V[i])[:, :-1], axis=0) for i in range(G)]  # per interval start
    mean_speed = sum(float(s.sum()) * t / NODES for s, t in zip(speed, seg)) / float(seg.sum())  # over time
    entry = np.stack([sol.value(P[i])[:, 0] for i in range(G)])  # where gate i is passed
    offsets = gate_offsets(entry, track.positions, track.yaws)
    return {"track": track.name, "lap_s": float(seg.sum()), "segments_s": seg.round(4).tolist(),
            "pass_offsets_m": offsets.round(3).tolist(),  # per gate: metres from its centre, across and up
            "top_speed_m_s": float(max(s.max() for s in speed)), "mean_speed_m_s": mean_speed, "_path": path}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tracks", nargs="+", help="track names, files or folders (as `agileflight eval --tracks`)")
    ap.add_argument("--quad", default="uzh_racing", help="drone model (default: uzh_racing)")
    ap.add_argument("--no-drag", action="store_true", help="leave drag out")
    ap.add_argument("--json", help="write the results here")
    ap.add_argument("--plot", help="PNG of the optimal lines on each track (top view)")
    ap.add_argument("--through-centres", action="store_true", help="pass every gate through its centre")
    ap.add_argument("--tilt-rate", action="store_true",
                    help="turn the thrust direction no faster than the drone's roll and pitch rate limits allow "
                         "(the norm of max_rates' first two): a tighter bound, still below what the drone can fly")
    args = ap.parse_args()
    q = load_quad(args.quad)
    drag = 0.0 if args.no_drag else float(min(q.drag))
    thrust = 4.0 * q.thrust_max
    tilt_rate = float(math.hypot(q.max_rates[0], q.max_rates[1])) if args.tilt_rate else 0.0
    print(f"{args.quad}: {q.mass} kg, thrust <= {thrust:.1f} N, drag {drag} N s/m, radius {q.radius} m"
          + (f", thrust direction turning <= {tilt_rate:.1f} rad/s" if tilt_rate else ""))
    results = []
    for track in resolve_tracks(args.tracks):
        pm = point_mass_lap(track, q.mass, thrust, q.radius, drag, through_centres=args.through_centres,
                            tilt_rate=tilt_rate)
        results.append((track, pm))
        print(f"  {track.name:<16} lap >= {pm['lap_s']:.3f} s (top speed {pm['top_speed_m_s']:.1f} m/s, "
              f"mean {pm['mean_speed_m_s']:.1f} m/s)")
    if args.json:
        clean = lambda r: {k: v for k, v in r.items() if not k.startswith("_")}  # noqa: E731
        out = {"quad": args.quad, "mass": q.mass, "thrust_n": thrust, "drag": drag, "radius": q.radius,
               "through_centres": args.through_centres, "tilt_rate": tilt_rate,
               "tracks": [clean(pm) for _, pm in results]}
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from agileflight.sim.gates import GateGeometry
        from agileflight.tracks.plot import draw_top

        fig, axes = plt.subplots(1, len(results), figsize=(6 * len(results), 5), dpi=110, squeeze=False)
        for ax, (track, pm) in zip(axes[0], results):
            draw_top(ax, track, GateGeometry().frame_width)
            ax.plot(pm["_path"][:, 0], pm["_path"][:, 1], color="tab:green", lw=1.3, label=f"point mass {pm['lap_s']:.3f} s")
            ax.set_title(f"{track.name}: minimum-time lap of a point mass ({args.quad})", fontsize=9)
            ax.legend(fontsize=8, loc="lower right")
            ax.set_aspect("equal")
        fig.tight_layout()
        fig.savefig(args.plot)


if __name__ == "__main__":
    main()
