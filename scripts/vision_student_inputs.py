"""What a vision student needs to imitate a state teacher: measured on the teacher's own flight,
or with --student on a distilled student's own flight (labelled by the teacher).

Flies the teacher alone (DAgger's beta = 1; with --student, that student alone: beta = 0) on
the distillation config's training tracks and reports:
- how often the next gate (grey level 255) and any gate is in the onboard image, per
  horizontal field of view;
- how well an MLP predicts the teacher's labels from subsets of its observation (R~ v w;
  with the previous action; with the next gate's centre or the gate vectors; all 40 values):
  the information each input carries, on held-out samples; with --student, that student's
  own error on the same held-out samples beside them;
- with --cnn-steps, the CNN student regressed offline on the images with and without the
  previous action (held-out MSE);
- with --bc-tracks, that student (with the previous action) flown on in-family test tracks:
  behaviour cloning without DAgger.

    python scripts/vision_student_inputs.py --teacher models/generalist_state_spline/model.pt \\
        --hfov 90 120 --cnn-steps 1500 --bc-tracks 12 --json docs/vision_student_inputs.json
    python scripts/vision_student_inputs.py --config configs/experiments/generalist_vision.yaml \\
        --teacher models/generalist_vision_body_broad/teacher.pt --student models/generalist_vision_body_broad/model.pt \\
        --hfov 120 --iterations 12 --json docs/vision_student_own_flight.json
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
from pathlib import Path

import torch
from torch import nn

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from agileflight.envs.racing import initial_action  # noqa: E402
from agileflight.eval.evaluate import Policy, evaluate, load_policy, make_ppo  # noqa: E402
from agileflight.tracks.library import resolve_tracks  # noqa: E402
from agileflight.training.config import load_distill_config  # noqa: E402
from agileflight.training.dagger import Samples, fly_mixture, imitation_loss  # noqa: E402
from agileflight.training.distill import Distiller  # noqa: E402
from agileflight.training.rollout import EpisodeStats  # noqa: E402

CONFIG = ROOT / "configs" / "experiments" / "generalist_vision_distill.yaml"
INPUTS = {"R v w": list(range(12)), "R v w + previous action": list(range(16)),
          "R v w + gate vectors": list(range(12)) + list(range(16, 40)), "all 40": list(range(40))}
# fitted after everything else (the figures above keep their random draws): the next gate's
# centre from the drone, three values appended to the teacher's 40
CENTRE_INPUT = ("R v w + previous action + next gate centre", list(range(16)) + [40, 41, 42])


def teacher_flight(config: Path, teacher: str, hfov: float, iterations: int, runs_dir: str,
                   student: str | None = None) -> tuple[Distiller, Samples]:
    cfg = load_distill_config(config, [f"teacher={teacher}", f"run=inputs_{hfov:g}", "threads=1",
                                       f"env.image.camera.hfov_deg={hfov}", "ppo.network.cnn_previous_action=true"])
    d = Distiller(cfg, runs_dir=runs_dir, quiet=True)
    if student is not None:
        d.student.load_state_dict(load_policy(student).ppo.state_dict())
    beta = 0.0 if student is not None else 1.0
    obs, stats, parts = d.env.reset(), EpisodeStats(), []
    for it in range(iterations):
        s, obs, rewards, _ = fly_mixture(d.env, d.student, d.teacher, obs, cfg.rollout_steps, beta, d.gen, stats,
                                         d.teacher_env)
        parts.append(s)
        switched = d.tasks.step(it, rewards.sum(0).numpy())
        if switched:
            d.env.set_tracks(list(switched), list(switched.values()))
            obs = d.env.observation()
    d.tasks.close()
    return d, Samples.cat(parts)


def split(n: int, gen: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    perm = torch.randperm(n, generator=gen)
    return perm[: int(0.8 * n)], perm[int(0.8 * n):]


def with_centre(x: torch.Tensor, teacher_obs: torch.Tensor) -> torch.Tensor:
    """The normalized teacher observation `x` with the next gate's centre (standardized) appended."""
    centre = teacher_obs[:, 16:28].reshape(-1, 4, 3).mean(1)
    return torch.cat([x, (centre - centre.mean(0)) / (centre.std(0) + 1e-6)], 1)


def mlp_fit(x: torch.Tensor, y: torch.Tensor, cols: list[int], gen: torch.Generator, steps: int = 3000) -> float:
    tr, te = split(len(y), gen)
    net = nn.Sequential(nn.Linear(len(cols), 256), nn.Tanh(), nn.Linear(256, 256), nn.Tanh(), nn.Linear(256, 4))
    opt = torch.optim.Adam(net.parameters(), 1e-3)
    for _ in range(steps):
        i = tr[torch.randint(len(tr), (512,), generator=gen)]
        loss = (net(x[i][:, cols]) - y[i]).pow(2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        return float((net(x[te][:, cols]) - y[te]).pow(2).mean())


def cnn_fit(d: Distiller, data: Samples, previous_action: bool, steps: int, gen: torch.Generator):
    cfg = d.cfg
    net = dataclasses.replace(cfg.ppo.network, cnn_previous_action=previous_action)
    student = make_ppo(dataclasses.replace(cfg.ppo, network=net), cfg.env, "cpu", initial_action(cfg.env))
    if d.teacher_env is None:  # the teacher sees what the student sees: its statistics, as in distill
        student.norm.load_state_dict(d.teacher.norm.state_dict())
    else:  # a teacher of another observation (body frame): the student's own statistics (distill
        # fits them on its first iteration's states, this fit on all of `data`)
        student.norm.update(data.obs)
    x = student.norm(data.obs)
    tr, te = split(len(data), gen)
    te = te[:4096]
    opt = torch.optim.Adam(student.actor.parameters(), 3e-4, eps=1e-5)
    for _ in range(steps):
        i = tr[torch.randint(len(tr), (256,), generator=gen)]
        with torch.autocast("cpu", dtype=torch.bfloat16):
            mean = student.actor(x[i], data.images[i])[0]
        loss = (mean.float() - data.labels[i]).pow(2).mean()
        opt.zero_grad()
        loss.backward()
        nn.utils.clip_grad_norm_(student.actor.parameters(), 1.0)
        opt.step()
    with torch.no_grad():
        mse = float((student.actor(x[te], data.images[te])[0] - data.labels[te]).pow(2).mean())
    return student, mse


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default=str(CONFIG), help="the distillation config whose env and tracks are flown")
    p.add_argument("--teacher", default="models/generalist_state_spline/model.pt")
    p.add_argument("--student", help="a distilled student checkpoint to fly instead of the teacher (beta = 0)")
    p.add_argument("--hfov", type=float, nargs="+", default=[90.0, 120.0], help="fields of view to measure (degrees)")
    p.add_argument("--iterations", type=int, default=10, help="iterations of 128 slots x 100 steps per field of view")
    p.add_argument("--cnn-steps", type=int, default=0, help="offline CNN regression steps (0: skip)")
    p.add_argument("--bc-tracks", type=int, default=0, help="in-family spline test tracks to fly the BC student on")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", help="write the figures here")
    args = p.parse_args()
    torch.set_num_threads(1)
    gen = torch.Generator().manual_seed(args.seed)
    config = Path(args.config).resolve()
    out: dict = {"teacher": args.teacher, "student": args.student, "config": str(config.relative_to(ROOT)),
                 "iterations": args.iterations, "visible": {}}
    with tempfile.TemporaryDirectory() as tmp:
        first = None
        for hfov in args.hfov:
            d, data = teacher_flight(config, args.teacher, hfov, args.iterations, tmp, args.student)
            lit = data.images.flatten(1)
            out["visible"][f"{hfov:g}"] = {"samples": len(data), "next_gate": float((lit == 255).any(1).float().mean()),
                                           "any_gate": float((lit > 0).any(1).float().mean())}
            print(f"hfov {hfov:g}: next gate in view {out['visible'][f'{hfov:g}']['next_gate']:.1%}, "
                  f"any gate {out['visible'][f'{hfov:g}']['any_gate']:.1%} ({len(data):,} samples)", flush=True)
            if first is None:
                first = (hfov, d, data)
        hfov, d, data = first
        x = with_centre(d.teacher.norm(data.teacher_obs).float(), data.teacher_obs)  # what the teacher saw
        out["label_variance"] = float(data.labels.var(0).mean())
        out["mlp_mse"] = {name: mlp_fit(x, data.labels, cols, gen) for name, cols in INPUTS.items()}
        print(f"labels: variance {out['label_variance']:.4f}; MLP held-out MSE at hfov {hfov:g}: "
              + ", ".join(f"{k} {v:.4f}" for k, v in out["mlp_mse"].items()), flush=True)
        if args.student:  # on held-out samples drawn as the MLPs' are
            _, te = split(len(data), gen)
            out["student_mse"] = imitation_loss(d.student, data.select(te))
            print(f"the student on held-out samples: MSE {out['student_mse']:.4f}", flush=True)
        if args.cnn_steps:
            out["cnn_steps"] = args.cnn_steps
            out["cnn_mse"] = {}
            for prev in (False, True):
                student, mse = cnn_fit(d, data, prev, args.cnn_steps, gen)
                out["cnn_mse"]["with previous action" if prev else "R v w only"] = mse
                print(f"CNN student, {'with' if prev else 'without'} the previous action: held-out MSE {mse:.4f}", flush=True)
            if args.bc_tracks:
                tracks = [t for t in resolve_tracks([str(ROOT / "configs" / "testset")]) if "spline" in t.name]
                res = evaluate(Policy(student, d.cfg.env, 0, "behaviour cloning"), tracks[: args.bc_tracks],
                               runs=2, steps=600, seed=args.seed)
                out["bc_flight"] = {"tracks": len(res["tracks"]), "runs": 2, "steps": 600,
                                    "success_rate": res["success_rate"],
                                    "mean_gates": sum(t["mean_gates"] for t in res["tracks"]) / len(res["tracks"])}
                print(f"BC student on {len(res['tracks'])} test tracks: success {res['success_rate']:.0%}, "
                      f"{out['bc_flight']['mean_gates']:.2f} gates per run", flush=True)
        name, cols = CENTRE_INPUT
        out["mlp_mse"][name] = mlp_fit(x, data.labels, cols, gen)
        print(f"MLP on {name}: held-out MSE {out['mlp_mse'][name]:.4f}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
