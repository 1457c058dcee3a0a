"""The ball condition on inertial estimates against bodies with analytic moments."""

from __future__ import annotations

import numpy as np
import pytest

from rattle6d.exceptions import ParameterError
from rattle6d.model.parameters import InertialParameters
from rattle6d.model.plausibility import fits_in_ball, second_moment_trace_kgm2


def _named(mass_kg, com_m, principal_kgm2):
    return InertialParameters(mass_kg, com_m, np.diag(principal_kgm2)).named()


def test_thin_shell_is_the_boundary():
    """A thin spherical shell of radius a (I = 2/3 m a^2) fills the ball of radius a exactly."""
    m, a = 3.0, 0.4
    shell = _named(m, [0, 0, 0], [2 / 3 * m * a**2] * 3)
    assert second_moment_trace_kgm2(InertialParameters.from_named(shell)) == pytest.approx(
        m * a**2, rel=1e-12
    )
    assert fits_in_ball(shell, a * (1 + 1e-9))
    assert not fits_in_ball(shell, a * (1 - 1e-6))
    solid = _named(m, [0, 0, 0], [0.4 * m * a**2] * 3)  # solid ball: 3/5 m a^2 < m a^2
    assert fits_in_ball(solid, a)


def test_offset_point_mass_fits_when_its_distance_does():
    """A near-point mass at c fits in the ball about CM0 iff |c| <= r (parallel axis)."""
    c = np.array([0.3, -0.4, 0.0])  # |c| = 0.5
    body = _named(10.0, c, [1e-6, 1e-6, 1e-6])
    assert fits_in_ball(body, 0.5001)
    assert not fits_in_ball(body, 0.499)


def test_the_cargo_bag_robot_and_a_diverged_estimate():
    """Truth of the ISS cargo-bag robot fits its 0.5 m reach; a filter's 146 kg m^2 does not.

    The estimate is the one pushed into the NMPC at t = 16 s of the nominal run on the
    JPM -> US Lab route (seed 0) that ended in a collision.
    """
    truth = InertialParameters(
        15.2716,
        [-0.149934, 0.00338152, -0.0220163],
        [
            [0.227294, 0.0158694, -0.108095],
            [0.0158694, 0.959654, 0.00233314],
            [-0.108095, 0.00233314, 0.981364],
        ],
    ).named()
    diverged = np.array(
        [15.2915, -0.2267, -0.1049, -0.0229, 146.597, 2.409, 145.797, -0.4069, -1.0806, 4.045]
    )
    InertialParameters.from_named(diverged)  # positive definite, triangle inequality: "physical"
    assert fits_in_ball(truth, 0.5)
    assert not fits_in_ball(diverged, 0.5)


def test_planar_and_invalid_inputs():
    """The 3-DOF subset uses the disc condition; non-physical or non-finite is rejected."""
    m, r = 9.0, 0.2
    assert fits_in_ball([m, 0.0, 0.0, 0.5 * m * r**2], r)  # uniform disc
    assert not fits_in_ball([m, 0.15, 0.0, 0.5 * m * r**2], r)  # offset: 0.5 r^2 + 0.0225 > r^2
    assert not fits_in_ball([m, 0.0, 0.0, -1.0], r)
    assert not fits_in_ball(np.full(10, np.nan), r)
    assert not fits_in_ball(
        _named(1.0, [0, 0, 0], [1.0, 1.0, 1.0]) * [1, 1, 1, 1, 1, 1, 5, 1, 1, 1], 10.0
    )
    with pytest.raises(ParameterError):
        fits_in_ball(_named(1.0, [0, 0, 0], [1.0, 1.0, 1.0]), 0.0)
