"""`agileflight render --checkpoint CKPT --track T --out flight.gif|strip.png`: the onboard view."""
from __future__ import annotations

from pathlib import Path

from agileflight.commands import at_least


def _render(args) -> int:
    from agileflight.config import ConfigError, config_path
    from agileflight.eval.evaluate import load_policy
    from agileflight.progress import progress
    from agileflight.render.camera import load_camera
    from agileflight.render.gates import GateImageConfig
    from agileflight.render.onboard import animation_frames, strip_steps, write_strip
    from agileflight.tracks.library import resolve_tracks
    from agileflight.viz.flight import fly
    from agileflight.viz.replay import frame_steps, write_animation

    suffix = Path(args.out).suffix.lower()
    if suffix not in (".gif", ".png"):  # found before the flight, not after it
        raise ConfigError(f"--out {args.out}: write a .gif (animation) or a .png (strip of --frames moments)")
    tracks = resolve_tracks([args.track])
    if len(tracks) != 1:
        raise ConfigError(f"--track {args.track}: names {len(tracks)} tracks; give one")
    policy = load_policy(args.checkpoint, args.device)
    # by default a vision policy's own image (camera, gates drawn): what it flew on
    if policy.env_cfg.observation == "vision":
        own = policy.env_cfg.image
    else:
        own = GateImageConfig(camera=load_camera(config_path("cameras", "default.yaml")))
    gates = args.gates or own.gates
    cfg = GateImageConfig(camera=load_camera(args.camera) if args.camera else own.camera, gates=gates,
                          levels=own.levels if gates == own.gates else [])
    with progress(args.quiet) as bar:
        task = bar.add_task(f"flying {tracks[0].name}, control steps", total=args.max_steps)
        flight = fly(policy, tracks[0], max_steps=args.max_steps, laps=args.laps, tick=lambda: bar.advance(task))
        bar.remove_task(task)
        if suffix == ".png":
            bar.add_task(f"writing {args.out}", total=None)
            out = write_strip(flight, cfg, args.out, count=args.frames)
            shown = f"{len(strip_steps(flight.steps, args.frames))} moments"
        else:
            task = bar.add_task("drawing frames", total=len(frame_steps(flight.steps, args.stride)))
            frames = animation_frames(flight, cfg, args.stride, args.dpi, tick=lambda: bar.advance(task))
            bar.remove_task(task)
            bar.add_task(f"writing {args.out}", total=None)
            out = write_animation(frames, args.out, args.fps)
            shown = f"{len(frames)} frames at {args.fps:g} fps"
    laps = ", ".join(f"{t:.2f} s" for t in flight.lap_times) or "none"
    end = f", crashed ({flight.crash})" if flight.crash else ""
    print(f"wrote {out}: {shown}, {flight.steps * flight.dt:.2f} s of flight, laps {laps}{end}")
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "render", help="fly a checkpoint and show its onboard camera view beside the top view (GIF or PNG strip)",
        description="Fly the deterministic policy from the track's start (no jitter, nominal drone) and draw what "
        "the onboard camera sees: the next gates' frames, the next one brightest (the vision agent's input), "
        "beside the top view with the drone, its field of view and the next gate. The flight ends at a crash, "
        "after --laps laps or after --max-steps steps.")
    p.add_argument("--checkpoint", required=True, help="a checkpoint file (.pt) from train or pull")
    p.add_argument("--track", required=True, help="a library name (splits) or a track YAML file")
    p.add_argument("--out", required=True, help="the picture to write: .gif (animation) or .png (strip)")
    p.add_argument("--camera", help="camera YAML (default: a vision checkpoint's own camera, else "
                   "configs/cameras/default.yaml)")
    p.add_argument("--gates", type=at_least(1), help="upcoming gates drawn, the next brightest (default: a vision "
                   "checkpoint's own, else 3)")
    p.add_argument("--frames", type=at_least(1), default=6, help="moments in a .png strip (default 6)")
    p.add_argument("--max-steps", type=at_least(1), default=1000, help="control steps at most (default 1000 = 20 s)")
    p.add_argument("--laps", type=at_least(0), default=1, help="stop after this many laps; 0 flies all of --max-steps "
                   "(default 1)")
    p.add_argument("--stride", type=at_least(1), default=2, help="GIF: one frame every STRIDE control steps (default 2)")
    p.add_argument("--fps", type=at_least(0.1, float), default=25.0,
                   help="GIF frames per second (default 25: real time with the default stride at 50 Hz control)")
    p.add_argument("--dpi", type=at_least(20), default=80, help="GIF resolution: 80 gives about 760 x 340 pixels on SplitS "
                   "(default 80)")
    p.add_argument("--device", default="cpu", help="torch device of the policy and simulator (default cpu)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_render)
