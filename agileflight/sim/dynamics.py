"""Batched quadrotor rigid-body dynamics as a pure step function of (state, command).

One tensor row per drone. Per sub-step: body-rate controller, X-frame mixing with per-motor
clamping, exact first-order motor response, then RK4 of the rigid body with the motor
thrusts held over the sub-step (as Flightmare does).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from agileflight.sim.model import QuadParams

GRAVITY = 9.81


@dataclass
class QuadState:
    pos: torch.Tensor  # [N, 3] world position
    quat: torch.Tensor  # [N, 4] attitude R_WB as [w, x, y, z]
    vel: torch.Tensor  # [N, 3] world velocity
    omega: torch.Tensor  # [N, 3] body rates
    motors: torch.Tensor  # [N, 4] motor thrusts [N]

    def clone(self) -> "QuadState":
        return QuadState(*(t.clone() for t in self.as_tuple()))

    def as_tuple(self) -> tuple[torch.Tensor, ...]:
        return (self.pos, self.quat, self.vel, self.omega, self.motors)

    def index(self, idx) -> "QuadState":
        return QuadState(*(t[idx] for t in self.as_tuple()))

    def assign(self, idx, other: "QuadState") -> None:
        """Write `other`'s rows into rows `idx` in place."""
        for t, o in zip(self.as_tuple(), other.as_tuple()):
            t[idx] = o

    @staticmethod
    def hover(pos: torch.Tensor, yaw: torch.Tensor, params: QuadParams) -> "QuadState":
        """At rest at `pos` with heading `yaw`, motors at hover thrust."""
        n = pos.shape[0]
        half = 0.5 * yaw
        quat = torch.stack([torch.cos(half), torch.zeros_like(half), torch.zeros_like(half), torch.sin(half)], -1)
        zeros = torch.zeros(n, 3, dtype=pos.dtype, device=pos.device)
        motors = params.hover_thrust().to(pos.dtype).unsqueeze(-1).expand(n, 4).clone()
        return QuadState(pos.clone(), quat, zeros, zeros.clone(), motors)


def rotation_matrix(q: torch.Tensor) -> torch.Tensor:
    """[N, 4] unit quaternions [w, x, y, z] -> [N, 3, 3] rotation matrices R_WB."""
    w, x, y, z = q.unbind(-1)
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    return torch.stack(
        [
            1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy),
            2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx),
            2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy),
        ],
        -1,
    ).reshape(-1, 3, 3)


def _cross(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    # Written out so that torch.compile fuses it with its neighbours.
    ax, ay, az = a.unbind(-1)
    bx, by, bz = b.unbind(-1)
    return torch.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], -1)


def _matvec4(M: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """[N, 4] rows times a shared [4, 4] matrix: (M v_n) for every row, as fusable pointwise ops."""
    return (v.unsqueeze(1) * M.unsqueeze(0)).sum(-1)


def _derivatives(quat, vel, omega, thrust, torque, p: QuadParams):
    """Time derivatives of (pos, quat, vel, omega) with motor thrust and torque held fixed.

    Everything is elementwise on [N] columns (no batched matmuls) so that one compiled
    kernel can evaluate it; R is applied column by column.
    """
    w, x, y, z = quat.unbind(-1)
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    r00, r01, r02 = 1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)
    r10, r11, r12 = 2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx)
    r20, r21, r22 = 2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)
    vx, vy, vz = vel.unbind(-1)
    dx, dy, dz = p.drag.unbind(-1)
    # linear body drag: F = -R diag(d) R^T v
    bx = dx * (r00 * vx + r10 * vy + r20 * vz)
    by = dy * (r01 * vx + r11 * vy + r21 * vz)
    bz = dz * (r02 * vx + r12 * vy + r22 * vz)
    inv_m = 1.0 / p.mass
    acc = torch.stack(
        [
            (r02 * thrust - (r00 * bx + r01 * by + r02 * bz)) * inv_m,
            (r12 * thrust - (r10 * bx + r11 * by + r12 * bz)) * inv_m,
            (r22 * thrust - (r20 * bx + r21 * by + r22 * bz)) * inv_m - GRAVITY,
        ],
        -1,
    )
    ox, oy, oz = omega.unbind(-1)
    dquat = 0.5 * torch.stack(
        [
            -x * ox - y * oy - z * oz,
            w * ox + y * oz - z * oy,
            w * oy + z * ox - x * oz,
            w * oz + x * oy - y * ox,
        ],
        -1,
    )
    J = p.inertia
    domega = (torque - _cross(omega, J * omega)) / J
    return vel, dquat, acc, domega


def motor_command(omega: torch.Tensor, cmd: torch.Tensor, p: QuadParams) -> torch.Tensor:
    """Body-rate controller and mixer: desired per-motor thrusts [N, 4], clamped.

    tau = J K (w_ref - w) + w x J w; f = A^-1 [T, tau]; each motor clamped to its range.
    """
    J = p.inertia
    tau = J * p.rate_gain * (cmd[:, 1:] - omega) + _cross(omega, J * omega)
    f = _matvec4(p.unmix, torch.cat([cmd[:, :1], tau], dim=-1))
    return torch.maximum(torch.minimum(f, p.thrust_max.unsqueeze(-1)), p.thrust_min.unsqueeze(-1))


def substep(pos, quat, vel, omega, motors, cmd, p: QuadParams, h: float, alpha: float):
    """One sub-step of h seconds: controller, motors (exact first order), RK4 of the body."""
    target = motor_command(omega, cmd, p)
    motors = target + (motors - target) * alpha
    wrench = _matvec4(p.mix, motors)
    thrust, torque = wrench[:, 0], wrench[:, 1:]
    k1 = _derivatives(quat, vel, omega, thrust, torque, p)
    k2 = _derivatives(quat + 0.5 * h * k1[1], vel + 0.5 * h * k1[2], omega + 0.5 * h * k1[3], thrust, torque, p)
    k3 = _derivatives(quat + 0.5 * h * k2[1], vel + 0.5 * h * k2[2], omega + 0.5 * h * k2[3], thrust, torque, p)
    k4 = _derivatives(quat + h * k3[1], vel + h * k3[2], omega + h * k3[3], thrust, torque, p)
    s = h / 6.0
    pos = pos + s * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
    quat = quat + s * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    vel = vel + s * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
    omega = omega + s * (k1[3] + 2 * k2[3] + 2 * k3[3] + k4[3])
    quat = quat / quat.norm(dim=-1, keepdim=True)
    return pos, quat, vel, omega, motors


def motor_alpha(h: float, motor_tau: float) -> float:
    """Fraction of the motor thrust error left after h seconds of first-order response."""
    return 0.0 if motor_tau <= 0 else math.exp(-h / motor_tau)


def step(state: QuadState, cmd: torch.Tensor, p: QuadParams, dt: float, substeps: int, substep_fn=substep) -> QuadState:
    """Advance every drone by one control step of `dt` seconds in `substeps` RK4 sub-steps.

    cmd: [N, 4] collective thrust [N] and body-rate setpoints [rad/s], held over the step.
    `substep_fn` may be a torch.compile'd `substep` (see agileflight.sim.simulator).
    """
    h = dt / substeps
    alpha = motor_alpha(h, p.motor_tau)
    s = state.as_tuple()
    for _ in range(substeps):
        s = substep_fn(*s, cmd, p, h, alpha)
    return QuadState(*s)
