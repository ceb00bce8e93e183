"""Quad model files: the published parameters as converted into configs/quads/."""
from __future__ import annotations

import pytest
import torch

from agileflight.sim.model import QuadParams, load_quad


def test_kolibri_matches_the_published_file():
    # uzh-rpg/marl-racing params/quads/kolibri.yaml: mass 0.220 kg, rotors at (+-0.041, +-0.041) m,
    # 3.5 N per motor, inertia [1.42e-4, 1.65e-4, 2.13e-4] kg m^2, rates [10, 10, 4] rad/s,
    # motor time constant 0.033 s, torque constant 0.00804 Nm/N
    q = load_quad("kolibri")
    assert (q.mass, q.arm_x, q.arm_y, q.thrust_max, q.motor_tau, q.kappa) == (0.220, 0.041, 0.041, 3.5, 0.033, 0.00804)
    assert q.inertia == pytest.approx((1.42e-4, 1.65e-4, 2.13e-4), rel=1e-12)
    assert q.max_rates == (10.0, 10.0, 4.0)
    params = QuadParams.build(q, 2)
    hover = 0.220 * 9.81 / 4
    assert torch.allclose(params.hover_thrust(), torch.full((2,), hover))
    # four equal motor thrusts at hover: total thrust m g, no torque about any axis
    wrench = params.mix @ torch.full((4,), hover)
    assert torch.allclose(wrench, torch.tensor([0.220 * 9.81, 0.0, 0.0, 0.0]), atol=1e-6)
    assert torch.allclose(params.inertia[0], torch.tensor([1.42e-4, 1.65e-4, 2.13e-4]))
    assert 4 * q.thrust_max / (q.mass * 9.81) == pytest.approx(6.487, abs=1e-3)  # thrust-to-weight


def test_the_6n_variant_differs_from_the_racing_quad_only_in_its_thrust_limit():
    import dataclasses

    from agileflight.sim.model import load_quad

    base, capped = load_quad("uzh_racing"), load_quad("uzh_racing_6n")
    assert capped.thrust_max == 6.0 and base.thrust_max == 8.5
    assert dataclasses.replace(capped, name=base.name, thrust_max=base.thrust_max) == base
