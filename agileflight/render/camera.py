"""A pinhole camera fixed to the drone's body, looking forward and tilted up.

Frames. Body: x forward, y left, z up (the simulator's FLU body; R_WB from the attitude
quaternion [w, x, y, z]). Camera: x right, y down, z along the optical axis (the usual
computer-vision frame). The optical axis is the body x axis pitched up by `tilt_deg` about
the body y axis, as on FPV racing drones, whose camera is tilted up so that it looks ahead
while the drone pitches forward to accelerate.

Pixels. Pixel (row v, column u) covers [u, u+1] x [v, v+1] in image coordinates; its centre
is (u + 0.5, v + 0.5). The principal point is the image centre, pixels are square:
  f = (width / 2) / tan(hfov / 2),   x_img = width/2 + f X/Z,   y_img = height/2 + f Y/Z.

Defaults. 84 x 84 is the image size of the paper agileflight implements (Green et al.,
"Bridging Performance and Generalization in Reinforcement Learning for Agile Flight",
section "Policy Learning: From State to Vision"). That paper states neither the camera's field
of view nor its tilt, and the values of the vision work it builds on (Geles et al. 2024,
"Demonstrating Agile Flight from Pixels without State Estimation", RSS) could not be looked up
when this was written. The defaults below are therefore agileflight's own choice: a 90 degree
horizontal field of view and a 30 degree up-tilt, typical of FPV racing cameras. Both are
configurable (configs/cameras/default.yaml).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import torch

from agileflight.config import load, require


@dataclass
class CameraConfig:
    width: int = 84  # pixels (the paper's 84 x 84)
    height: int = 84  # pixels
    hfov_deg: float = 90.0  # horizontal field of view [deg] (agileflight's choice, see module doc)
    tilt_deg: float = 30.0  # optical axis pitched up from the body x axis [deg] (agileflight's choice)
    near: float = 0.05  # near clipping plane: depth along the optical axis [m]
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)  # camera centre in the body frame [m]

    def __post_init__(self) -> None:
        require(self.width > 0 and self.height > 0, "width/height", f"must be positive, got {self.width}x{self.height}")
        require(self.width <= 2048 and self.height <= 2048, "width/height", "at most 2048 pixels")
        require(0.0 < self.hfov_deg < 170.0, "hfov_deg", f"must be in (0, 170), got {self.hfov_deg}")
        require(-90.0 <= self.tilt_deg <= 90.0, "tilt_deg", f"must be in [-90, 90], got {self.tilt_deg}")
        require(self.near > 0.0, "near", f"must be positive, got {self.near}")

    @property
    def focal(self) -> float:
        """Focal length in pixels (the same along x and y: square pixels)."""
        return 0.5 * self.width / math.tan(math.radians(self.hfov_deg) / 2)

    @property
    def principal_point(self) -> tuple[float, float]:
        return 0.5 * self.width, 0.5 * self.height

    @property
    def vfov_deg(self) -> float:
        return math.degrees(2 * math.atan(0.5 * self.height / self.focal))


def load_camera(path: str | Path, overrides: list[str] | None = None) -> CameraConfig:
    """A CameraConfig from YAML (unknown keys and bad values are errors naming the field)."""
    return load(CameraConfig, path, overrides)


def body_to_camera(cfg: CameraConfig, device=None) -> torch.Tensor:
    """[3, 3] rotation R_CB: camera coordinates of a body-frame vector."""
    t = math.radians(cfg.tilt_deg)
    s, c = math.sin(t), math.cos(t)
    return torch.tensor(
        [[0.0, -1.0, 0.0],  # camera x (right) = -body y
         [s, 0.0, -c],  # camera y (down), tilted with the axis
         [c, 0.0, s]],  # optical axis: body x pitched up by tilt
        dtype=torch.float32, device=device,
    )


def quat_to_rotation(q: torch.Tensor) -> torch.Tensor:
    """[N, 4] unit quaternions [w, x, y, z] -> [N, 3, 3] R_WB (body to world)."""
    w, x, y, z = q.unbind(-1)
    return torch.stack(
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
         2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
         2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1,
    ).reshape(*q.shape[:-1], 3, 3)


def world_to_camera(cfg: CameraConfig, pos: torch.Tensor, quat: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Per drone, R_CW [N, 3, 3] and the camera centre in the world [N, 3]: p_C = R_CW (p_W - centre)."""
    r_wb = quat_to_rotation(quat.to(torch.float32))
    r_cb = body_to_camera(cfg, pos.device)
    r_cw = r_cb @ r_wb.transpose(-1, -2)
    offset = torch.tensor(cfg.offset, dtype=torch.float32, device=pos.device)
    centre = pos.to(torch.float32) + r_wb @ offset
    return r_cw, centre


def in_view(cfg: CameraConfig, pos: torch.Tensor, quat: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
    """[N] bool: each drone's point (world [N, 3]) projects inside its image, in front of the near plane."""
    r_cw, centre = world_to_camera(cfg, pos, quat)
    p = (r_cw @ (points.to(torch.float32) - centre).unsqueeze(-1)).squeeze(-1)  # camera frame: x right, y down, z ahead
    tx = 0.5 * cfg.width / cfg.focal  # tan of the half field of view, across and up
    ty = 0.5 * cfg.height / cfg.focal
    z = p[:, 2]
    return (z > cfg.near) & (p[:, 0].abs() <= tx * z) & (p[:, 1].abs() <= ty * z)
