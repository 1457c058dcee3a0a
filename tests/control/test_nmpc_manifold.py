"""Attitude on the manifold: quaternion sign, large errors and yaw wrap-around."""

from __future__ import annotations

import numpy as np
from nmpc_helpers import LIMITS, SHORT

from rattle6d.control import RtiController

THETA_ISS = np.array([15.27, 0.01, -0.02, 0.0, 0.3, 0.3, 0.3, 0, 0, 0])


def _quat(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.r_[np.sin(angle / 2) * axis, np.cos(angle / 2)]


def test_measured_quaternion_sign_does_not_matter(dynamics, tracking_models):
    dyn = dynamics["iss"]
    x = np.r_[0.02, 0, 0, _quat([1, 2, 3], 0.3), 0.01, 0, 0, 0, 0.02, 0]
    x_ref = np.tile(np.r_[0, 0, 0, 0, 0, 0, 1, np.zeros(6)], (SHORT.horizon_steps + 1, 1))
    x_ref[4:, 3:7] *= -1  # the reference itself changes hemisphere mid-horizon
    u_ref = np.zeros((SHORT.horizon_steps, 6))
    x_neg = x.copy()
    x_neg[3:7] *= -1
    a = RtiController(dyn, SHORT, LIMITS, tracking_models["iss"]).step(x, x_ref, u_ref, THETA_ISS)
    b = RtiController(dyn, SHORT, LIMITS, tracking_models["iss"]).step(
        x_neg, x_ref, u_ref, THETA_ISS
    )
    assert a.ok and b.ok
    np.testing.assert_allclose(a.u_sequence, b.u_sequence, atol=1e-12)
    # The rotation is undone: the torque opposes the attitude error axis.
    assert np.dot(a.u_body[3:], [1, 2, 3]) < 0


def test_large_attitude_error_is_solved_and_saturates_towards_the_reference(
    dynamics, tracking_models
):
    dyn = dynamics["iss"]
    x = np.r_[0, 0, 0, _quat([0, 0, 1], np.deg2rad(170)), np.zeros(6)]
    x_ref = np.tile(np.r_[0, 0, 0, 0, 0, 0, 1, np.zeros(6)], (SHORT.horizon_steps + 1, 1))
    step = RtiController(dyn, SHORT, LIMITS, tracking_models["iss"]).step(
        x, x_ref, np.zeros((SHORT.horizon_steps, 6)), THETA_ISS
    )
    assert step.ok
    assert step.u_body[5] == -LIMITS.torque_body_Nm[2]  # shortest way back: negative yaw


def test_yaw_error_wraps_around_pi(dynamics, tracking_models):
    dyn = dynamics["granite"]
    theta = np.array([31.4, 0.0, -0.115, 0.98])
    x = np.r_[0, 0, np.pi - 0.05, 0, 0, 0]
    x_ref = np.tile(np.r_[0, 0, -np.pi + 0.05, 0, 0, 0], (SHORT.horizon_steps + 1, 1))
    u_ref = np.zeros((SHORT.horizon_steps, 3))
    step = RtiController(dyn, SHORT, LIMITS, tracking_models["granite"]).step(
        x, x_ref, u_ref, theta
    )
    assert step.ok
    assert step.u_body[2] > 0  # 0.1 rad forward across pi, not 6.18 rad backwards
    shifted = x.copy()
    shifted[2] -= 2 * np.pi  # the same attitude one turn down
    again = RtiController(dyn, SHORT, LIMITS, tracking_models["granite"]).step(
        shifted, x_ref, u_ref, theta
    )
    np.testing.assert_allclose(again.u_sequence, step.u_sequence, atol=1e-9)
