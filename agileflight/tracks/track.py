"""The Track type: an ordered closed loop of square gates inside a bounds box."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Track:
    """A racetrack. Gates are passed in order and the loop closes back to gate 0.

    positions: [G, 3] gate centres (m, world frame, z up)
    yaws:      [G] pass directions (rad); a gate is passed along (cos yaw, sin yaw, 0)
    gate_size: inner opening of the square gates (m)
    bounds:    [6] xmin, ymin, zmin, xmax, ymax, zmax (m)
    start_position, start_yaw: the drone's start pose
    spline:    optional [K, 3] points of the reference curve the gates were placed on
    source:    where the track came from (file, generator and seed), for humans
    """

    name: str
    positions: np.ndarray
    yaws: np.ndarray
    gate_size: float
    bounds: np.ndarray
    start_position: np.ndarray
    start_yaw: float
    spline: np.ndarray | None = None
    source: str = ""
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.positions = np.asarray(self.positions, dtype=np.float64).reshape(-1, 3)
        self.yaws = np.asarray(self.yaws, dtype=np.float64).reshape(-1)
        self.bounds = np.asarray(self.bounds, dtype=np.float64).reshape(6)
        self.start_position = np.asarray(self.start_position, dtype=np.float64).reshape(3)
        self.start_yaw = float(self.start_yaw)
        self.gate_size = float(self.gate_size)
        if self.spline is not None:
            self.spline = np.asarray(self.spline, dtype=np.float64).reshape(-1, 3)
        if len(self.yaws) != len(self.positions):
            raise ValueError(
                f"track {self.name}: {len(self.positions)} gate positions but {len(self.yaws)} yaws"
            )

    @property
    def num_gates(self) -> int:
        return len(self.positions)

    @property
    def pass_directions(self) -> np.ndarray:
        """[G, 3] unit vectors along which each gate is passed."""
        return np.stack([np.cos(self.yaws), np.sin(self.yaws), np.zeros_like(self.yaws)], axis=1)

    def default_start(self, distance: float = 2.0) -> tuple[np.ndarray, float]:
        """The default start pose: `distance` m behind gate 0, facing it."""
        d = self.pass_directions[0]
        return self.positions[0] - distance * d, float(self.yaws[0])

    def key(self, decimals: int = 1) -> tuple:
        """A coarse fingerprint of the gate layout (for duplicate checks)."""
        return tuple(np.round(self.positions, decimals).ravel().tolist())

    def __repr__(self) -> str:
        return f"Track({self.name!r}, {self.num_gates} gates, gate_size={self.gate_size})"


def yaw_deg(yaw_rad: float) -> float:
    return math.degrees(yaw_rad)
