"""The racing task: N slots, each one drone on its own track, stepped as one batch.

Gymnasium-style on batches: `reset() -> obs`, `step(action) -> obs, reward, terminated,
truncated, info`. Finished slots are reset automatically; `info["final_obs"]` holds the
observation they ended in (to bootstrap truncated episodes). A slot's track can be replaced
with `set_tracks` without touching the other slots.

`observation: vision` also renders every slot's onboard image of the next gates after each
reset, step and track change (`env.image`, uint8 [N, H, W], agileflight/render/gates.py):
the vision actor's input beside the first PROPRIO_DIM values of the state observation, while
the returned observation stays the 40-value state its critic sees. With `observation: state`
nothing is rendered and `env.image` is None.
"""
from __future__ import annotations

import math

from dataclasses import dataclass, field

import numpy as np
import torch

from agileflight.config import require
from agileflight.envs.observation import FRAMES, GATES, gate_corners, obs_dim, state_observation
from agileflight.envs.reward import TERMS, RewardConfig, StepOutcome, reward_terms
from agileflight.envs.vision_reward import view_quality, vision_reward_terms
from agileflight.render.camera import in_view
from agileflight.render.gates import GateImageConfig, GateRenderer
from agileflight.sim.gates import opening_distance
from agileflight.sim.model import QuadParams, Randomization, load_quad
from agileflight.sim.simulator import SimConfig, Simulator
from agileflight.tracks.batch import stack_tracks
from agileflight.tracks.track import Track

CRASH_NONE, CRASH_GATE, CRASH_GROUND, CRASH_BOUNDS = 0, 1, 2, 3
CRASH_NAMES = {CRASH_NONE: "", CRASH_GATE: "gate", CRASH_GROUND: "ground", CRASH_BOUNDS: "bounds"}
OBSERVATIONS = ("state", "vision")


def initial_action(cfg: "EnvConfig") -> torch.Tensor:
    """The actor's initial mean: the nominal drone's hover command (no randomization), zero
    body rates; without it every first flight climbs out of the arena."""
    params = QuadParams.build(load_quad(cfg.sim.quad), 1, "cpu", Randomization())
    return torch.tensor([float(params.hover_command()[0]), 0.0, 0.0, 0.0])


@dataclass
class EnvConfig:
    sim: SimConfig = field(default_factory=SimConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    max_steps: int = 1500  # episode step limit (truncation, bootstrapped)
    start_jitter: tuple[float, float, float] = (0.8, 0.8, 0.6)  # uniform +- around the start [m]
    random_start_gate: float = 0.0  # probability that a training episode starts before a random gate
    # probability that a training episode starts from a random pose in front of a random gate
    # (as tracks people design start wherever they like, not lined up with gate 0)
    random_start_pose: float = 0.0
    start_pose_distance: tuple[float, float] = (1.5, 8.0)  # from the gate's centre [m]
    # at most this far off the gate's axis, seen from the gate; past 90 the pose may lie behind
    # the gate, and the drone has to fly round it to pass it the right way
    start_pose_bearing_deg: float = 75.0
    start_pose_height: float = 2.0  # +- around the gate's centre [m]
    start_pose_heading_deg: float = 60.0  # yaw at most this far off facing the gate
    max_gates: int = 10  # gate rows are padded to this width so any track fits a slot
    observation: str = "state"  # state | vision (also render env.image every step)
    # world (the paper's) | body: the state observation's vectors seen from the drone, so that a
    # layout looks the same however it is turned about the vertical (envs/observation.py)
    observation_frame: str = "world"
    # a gate farther than this [m] is observed at this distance in its direction, its shape kept
    # (0: off, the paper's); layouts larger than the training arena stay inside what was seen
    gate_distance_cap: float = 0.0
    # gates observed ahead (2: the paper's); each further one adds its 12 corner vectors from
    # the gate before it (envs/observation.py)
    gates_observed: int = GATES
    # the onboard image (camera, gates drawn, grey levels); its camera's tilt is also the
    # optical axis of the VB reward's view factor, whichever the observation
    image: GateImageConfig = field(default_factory=GateImageConfig)

    def __post_init__(self) -> None:
        require(self.observation in OBSERVATIONS, "observation",
                f"unknown {self.observation!r} (known: {', '.join(OBSERVATIONS)})")
        require(self.observation_frame in FRAMES, "observation_frame",
                f"unknown {self.observation_frame!r} (known: {', '.join(FRAMES)})")
        # the vision actor reads the state's first values as [R~, v, w]; in the body frame they differ
        require(self.observation_frame == "world" or self.observation == "state", "observation_frame",
                "body is for the state observation (the vision actor reads the world-frame [R~, v, w])")
        require(self.gate_distance_cap >= 0.0, "gate_distance_cap", f"must be >= 0 (0: off), got {self.gate_distance_cap}")
        require(self.gates_observed >= 1, "gates_observed", f"must be at least 1, got {self.gates_observed}")
        require(self.max_steps > 0, "max_steps", f"must be positive, got {self.max_steps}")
        require(all(j >= 0 for j in self.start_jitter), "start_jitter", "must be >= 0")
        require(0.0 <= self.random_start_gate <= 1.0, "random_start_gate", "must be in [0, 1]")
        require(0.0 <= self.random_start_pose <= 1.0, "random_start_pose", "must be in [0, 1]")
        require(self.random_start_gate + self.random_start_pose <= 1.0, "random_start_pose",
                "random_start_gate + random_start_pose must be at most 1")
        lo, hi = self.start_pose_distance
        require(0.0 < lo <= hi, "start_pose_distance", f"must be 0 < min <= max, got {self.start_pose_distance}")
        require(0.0 <= self.start_pose_bearing_deg <= 180.0, "start_pose_bearing_deg", "must be in [0, 180]")
        require(self.start_pose_height >= 0.0, "start_pose_height", "must be >= 0")
        require(0.0 <= self.start_pose_heading_deg <= 180.0, "start_pose_heading_deg", "must be in [0, 180]")


class RacingEnv:
    act_dim = 4

    def __init__(self, cfg: EnvConfig, tracks: list[Track], device: str | torch.device = "cpu", seed: int = 0):
        self.cfg = cfg
        self.obs_dim = obs_dim(cfg.gates_observed)
        self.num = len(tracks)
        self.device = torch.device(device)
        self.sim = Simulator(cfg.sim, self.num, self.device, seed=seed)
        self.gen = torch.Generator().manual_seed(seed + 1)
        self.dt = cfg.sim.control_dt
        self.tracks: list[Track] = list(tracks)
        self.gates = stack_tracks(self.tracks, self.device, max_gates=cfg.max_gates)
        self._update_track_tensors()
        n, dev = self.num, self.device
        f32 = dict(device=dev, dtype=torch.float32)
        self.next_gate = torch.zeros(n, dtype=torch.long, device=dev)
        self.steps = torch.zeros(n, dtype=torch.long, device=dev)
        self.action = torch.zeros(n, 4, **f32)
        self.action_filtered = torch.zeros(n, 4, **f32)
        self.dist = torch.zeros(n, **f32)
        self.last_gate0 = torch.full((n,), -1.0, **f32)  # time of the last pass of gate 0
        self.ep_return = torch.zeros(n, **f32)
        self.ep_gates = torch.zeros(n, dtype=torch.long, device=dev)
        self.ep_laps = torch.zeros(n, dtype=torch.long, device=dev)
        self.ep_best_lap = torch.full((n,), float("inf"), **f32)
        self.ep_terms = {k: torch.zeros(n, **f32) for k in TERMS + (("view",) if cfg.reward.view else ())}
        self.hover_action = self.sim.params.hover_command().to(dev)  # per slot (its drone's randomized mass)
        self.random_start = cfg.random_start_gate + cfg.random_start_pose
        self._obs = None
        self.renderer = GateRenderer(cfg.image, cfg.sim.gate) if cfg.observation == "vision" else None
        self.image: torch.Tensor | None = None  # [N, H, W] uint8 with observation: vision

    # ---------------------------------------------------------------- tracks
    def _update_track_tensors(self) -> None:
        self.corners = gate_corners(self.gates)
        self.start_pos = torch.tensor(np.stack([t.start_position for t in self.tracks]), dtype=torch.float32, device=self.device)
        self.start_yaw = torch.tensor([t.start_yaw for t in self.tracks], dtype=torch.float32, device=self.device)
        b = self.gates.bounds
        margin = self.sim.params.radius + 0.1
        self.safe_lo = b[:, :3] + margin
        self.safe_lo[:, 2] = torch.clamp(self.safe_lo[:, 2], min=self.sim.params.radius + 0.2)
        self.safe_hi = b[:, 3:] - margin

    def set_tracks(self, slots: list[int], tracks: list[Track]) -> None:
        """Give slots new tracks; those slots start a new episode on their next step."""
        if not slots:
            return
        for s, t in zip(slots, tracks):
            self.tracks[s] = t
        idx = torch.tensor(slots, dtype=torch.long, device=self.device)
        self.gates.assign(idx, stack_tracks(tracks, self.device, max_gates=self.cfg.max_gates))
        self._update_track_tensors()
        self._reset_slots(idx)
        if self._obs is not None:
            self._obs[idx] = self._observe()[idx]
            self._render()

    def observation(self) -> torch.Tensor:
        """The current observation of every slot (after reset, step or set_tracks)."""
        if self._obs is None:
            raise RuntimeError("observation(): call reset() first")
        return self._obs

    # ---------------------------------------------------------------- state
    SLOT_STATE = ("next_gate", "steps", "action", "action_filtered", "dist", "last_gate0",
                  "ep_return", "ep_gates", "ep_laps", "ep_best_lap")

    def state_dict(self) -> dict:
        """Every slot's episode as it stands and the random streams: with the same tracks
        set, load_state_dict continues each episode where it was (a bit-for-bit resume)."""
        if self._obs is None:
            raise RuntimeError("state_dict(): call reset() first")
        s = self.sim.state
        return {"sim": {k: v.clone() for k, v in zip(("pos", "quat", "vel", "omega", "motors"), s.as_tuple())},
                "slots": {k: getattr(self, k).clone() for k in self.SLOT_STATE},
                "ep_terms": {k: v.clone() for k, v in self.ep_terms.items()},
                "obs": self._obs.clone(), "gen": self.gen.get_state(), "sim_gen": self.sim.generator.get_state()}

    def load_state_dict(self, state: dict) -> None:
        n = state["obs"].shape[0]
        if n != self.num:
            raise ValueError(f"load_state_dict: the state holds {n} slots, this env has {self.num}")
        for k, v in state["sim"].items():
            setattr(self.sim.state, k, v.to(self.device).clone())
        for k in self.SLOT_STATE:
            setattr(self, k, state["slots"][k].to(self.device).clone())
        self.ep_terms = {k: v.to(self.device).clone() for k, v in state["ep_terms"].items()}
        self._obs = state["obs"].to(self.device).clone()
        self.gen.set_state(state["gen"])
        self.sim.generator.set_state(state["sim_gen"])
        self._render()

    # ---------------------------------------------------------------- reset
    def _reset_slots(self, idx: torch.Tensor, training_start: bool = True) -> None:
        n = idx.numel()
        if n == 0:
            return
        pos = self.start_pos[idx].clone()
        yaw = self.start_yaw[idx].clone()
        nxt = torch.zeros(n, dtype=torch.long, device=self.device)
        if training_start and self.random_start > 0:
            pos, yaw, nxt = self._training_starts(idx, pos, yaw, nxt)
        jitter = torch.tensor(self.cfg.start_jitter, dtype=torch.float32, device=self.device)
        pos = pos + (self._rand(n, 3) * 2 - 1) * jitter
        pos = torch.maximum(torch.minimum(pos, self.safe_hi[idx]), self.safe_lo[idx])
        self.sim.reset(idx, pos, yaw)
        self.next_gate[idx] = nxt
        self.steps[idx] = 0
        hover = torch.zeros(n, 4, device=self.device)
        hover[:, 0] = self.hover_action[idx]
        self.action[idx] = hover
        self.action_filtered[idx] = hover
        self.dist[idx] = self._gate_distance(pos, self.next_gate[idx], idx)
        self.last_gate0[idx] = -1.0
        self.ep_return[idx] = 0.0
        self.ep_gates[idx] = 0
        self.ep_laps[idx] = 0
        self.ep_best_lap[idx] = float("inf")
        for v in self.ep_terms.values():
            v[idx] = 0.0

    def _rand(self, *shape: int) -> torch.Tensor:
        return torch.rand(*shape, generator=self.gen).to(self.device)

    def _training_starts(self, idx, pos, yaw, nxt):
        """Training episodes that do not start at the track's start: with probability
        random_start_gate 2 m behind a random gate, facing it; with random_start_pose from a
        random pose in front of a random gate (distance, bearing off its axis, height, heading)."""
        cfg, n = self.cfg, idx.numel()
        u = self._rand(n)
        at_gate = u < cfg.random_start_gate
        at_pose = (u >= cfg.random_start_gate) & (u < self.random_start)
        if not bool((at_gate | at_pose).any()):
            return pos, yaw, nxt
        count = self.gates.count[idx]
        k = (self._rand(n) * count).long().clamp(max=count - 1)
        c = self.gates.centers[idx, k]
        gy = self.gates.yaws[idx, k]
        behind = c - 2.0 * torch.stack([torch.cos(gy), torch.sin(gy), torch.zeros_like(gy)], -1)
        pos = torch.where(at_gate[:, None], behind, pos)
        yaw = torch.where(at_gate, gy, yaw)
        if bool(at_pose.any()):
            lo, hi = cfg.start_pose_distance
            dist = lo + (hi - lo) * self._rand(n)
            bearing = gy + math.pi + math.radians(cfg.start_pose_bearing_deg) * (2 * self._rand(n) - 1)
            dz = cfg.start_pose_height * (2 * self._rand(n) - 1)
            posed = c + torch.stack([dist * torch.cos(bearing), dist * torch.sin(bearing), dz], -1)
            facing = torch.atan2(c[:, 1] - posed[:, 1], c[:, 0] - posed[:, 0])
            posed_yaw = facing + math.radians(cfg.start_pose_heading_deg) * (2 * self._rand(n) - 1)
            pos = torch.where(at_pose[:, None], posed, pos)
            yaw = torch.where(at_pose, posed_yaw, yaw)
        nxt = torch.where(at_gate | at_pose, k, nxt)
        return pos, yaw, nxt

    def _observe(self) -> torch.Tensor:
        return self.state_observation_as(self.cfg)

    def state_observation_as(self, cfg: EnvConfig) -> torch.Tensor:
        """Every slot's state observation as an env of `cfg` would give it (its frame, gate
        distance cap and gates observed): how a state teacher of another frame sees this env."""
        s = self.sim.state
        return state_observation(s.quat, s.vel, s.omega, self.action, s.pos, self.corners, self.next_gate,
                                 self.gates.count, cfg.observation_frame, cfg.gate_distance_cap,
                                 cfg.gates_observed)

    def _render(self) -> None:
        """The onboard image of every slot as it is now (observation: vision only)."""
        if self.renderer is not None:
            s = self.sim.state
            self.image = self.renderer.render(s.pos, s.quat, self.gates, self.next_gate)

    def reset(self, training: bool = True) -> torch.Tensor:
        self.random_start = self.cfg.random_start_gate + self.cfg.random_start_pose if training else 0.0
        self._reset_slots(torch.arange(self.num, device=self.device), training_start=training)
        self._obs = self._observe()
        self._render()
        return self._obs

    def _gate_distance(self, pos: torch.Tensor, gate: torch.Tensor, rows: torch.Tensor) -> torch.Tensor:
        """Distance [M] from pos [M, 3] of slots `rows` to their gate `gate` [M], as the progress
        term measures it (reward.progress_to)."""
        center = self.gates.centers[rows, gate]
        if self.cfg.reward.progress_to == "centre":
            return (center - pos).norm(dim=-1)
        half = self.gates.half_size[rows] - self.sim.params.radius - self.cfg.sim.gate.clearance
        g = self.gates
        return opening_distance(pos, center, g.cos[rows, gate], g.sin[rows, gate], half.clamp(min=0.0))

    # ---------------------------------------------------------------- step
    def action_to_command(self, action: torch.Tensor) -> torch.Tensor:
        """[-1, 1]^4 -> collective thrust in [0, 4 thrust_max] and body rates scaled by max_rates."""
        p = self.sim.params
        thrust = (action[:, 0] + 1.0) * 0.5 * 4.0 * p.thrust_max
        return torch.cat([thrust.unsqueeze(-1), action[:, 1:] * p.max_rates], -1)

    def step(self, action: torch.Tensor):
        if action.shape != (self.num, 4):
            raise ValueError(f"action: expected shape ({self.num}, 4), got {tuple(action.shape)}")
        action = action.to(self.device, torch.float32).clamp(-1.0, 1.0)
        rows = torch.arange(self.num, device=self.device)
        prev_pos = self.sim.state.pos
        self.sim.step(self.action_to_command(action))
        s = self.sim.state
        ev = self.sim.check(prev_pos, self.next_gate, self.gates)
        crashed = ev.crashed

        # progress is measured to the gate that was next before the step
        dist_after = self._gate_distance(s.pos, self.next_gate, rows)
        b = self.cfg.reward.lowpass_gain(self.dt)
        self.action_filtered = self.action_filtered + b * (action - self.action_filtered)
        rc = self.cfg.reward
        outcome = StepOutcome(dist_before=self.dist, dist_after=dist_after, passed=ev.passed, error=ev.error,
                              crashed=crashed, omega=s.omega, max_rates=self.sim.params.max_rates,
                              action=action, action_filtered=self.action_filtered)
        if rc.kind == "vision":
            rho = view_quality(s.quat, self.gates.yaws[rows, self.next_gate], self.cfg.image.camera.tilt_deg)
            terms = vision_reward_terms(rc, outcome, rho)
        else:
            terms = reward_terms(rc, outcome, self.gates.half_size)
        upcoming = torch.where(ev.passed, (self.next_gate + 1) % self.gates.count, self.next_gate)  # next after the step
        if rc.view:  # the gate to keep in sight now is the one next after this step
            seen = in_view(self.cfg.image.camera, s.pos, s.quat, self.gates.centers[rows, upcoming])
            terms["view"] = rc.view * (~seen).to(torch.float32)
        reward = sum(terms.values())
        self.action = action
        self.steps += 1
        t_now = self.steps.to(torch.float32) * self.dt

        # laps: every pass of gate 0 after the first closes a lap (gates are passed in order)
        through0 = ev.passed & (self.next_gate == 0)
        lap_done = through0 & (self.last_gate0 >= 0)
        lap_time = torch.where(lap_done, t_now - self.last_gate0, torch.full_like(t_now, float("inf")))
        self.ep_best_lap = torch.minimum(self.ep_best_lap, lap_time)
        self.ep_laps += lap_done.long()
        self.last_gate0 = torch.where(through0, t_now, self.last_gate0)
        self.ep_gates += ev.passed.long()
        self.next_gate = upcoming
        self.dist = self._gate_distance(s.pos, self.next_gate, rows)
        self.ep_return += reward
        for k, v in terms.items():
            self.ep_terms[k] += v

        terminated = crashed
        truncated = (self.steps >= self.cfg.max_steps) & ~terminated
        done = terminated | truncated
        obs = self._observe()
        cause = torch.where(ev.hit_gate, CRASH_GATE, torch.where(ev.hit_ground, CRASH_GROUND,
                            torch.where(ev.out_of_bounds, CRASH_BOUNDS, CRASH_NONE)))
        info = {
            "final_obs": obs,
            "done": done,
            "passed": ev.passed,
            "lap_done": lap_done,
            "lap_time": lap_time,
            "ep_return": self.ep_return.clone(),
            "ep_gates": self.ep_gates.clone(),
            "ep_laps": self.ep_laps.clone(),
            "ep_best_lap": self.ep_best_lap.clone(),
            "ep_length": self.steps.clone(),
            "crash_cause": torch.where(crashed, cause, torch.zeros_like(cause)),
            "terms": terms,
        }
        if bool(done.any()):
            idx = done.nonzero().flatten()
            info["ep_terms"] = {k: v[idx].clone() for k, v in self.ep_terms.items()}
            self._reset_slots(idx, training_start=self.random_start > 0)
            obs = obs.clone()
            obs[idx] = self._observe()[idx]
        self._obs = obs
        self._render()  # after the resets: the image belongs to the returned observation
        return obs, reward, terminated, truncated, info
