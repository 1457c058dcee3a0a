"""The NMPC's bound on the force's moment about the estimated centre of mass."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from nmpc_helpers import LIMITS, SHORT, rest_state

from rattle6d.control import ControlStatus, RtiController
from rattle6d.control.converged import IpoptController
from rattle6d.control.inequality_rows import moment_matrix, moment_rows
from rattle6d.model.mode import mode_spec

#: A held bag's composite CoM: 0.15 m behind CM0, slightly low (body frame) [m].
BAG_COM_M = np.array([-0.15, 0.003, -0.022])
ISS_THETA = np.r_[15.27, BAG_COM_M, 0.3, 0.35, 0.28, 0.0, 0.0, 0.0]
GRANITE_THETA = np.array([31.0, -0.15, 0.05, 1.2])


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_moment_matrix_is_the_cross_product_on_the_torque_axes(mode):
    spec = mode_spec(mode)
    rng = np.random.default_rng(1)
    for _ in range(5):
        c, f = rng.normal(size=3), rng.normal(size=3)
        if spec.planar:
            c[2] = f[2] = 0.0
        m = moment_matrix(spec, c[: spec.n_lin])
        full = np.cross(c, f)
        np.testing.assert_allclose(
            m @ f[: spec.n_lin], full[[a - 3 for a in spec.wrench_axes[spec.n_lin :]]]
        )


def test_moment_rows_are_the_moment_of_the_deviated_force():
    spec = mode_spec("iss")
    rng = np.random.default_rng(2)
    u_bar = rng.normal(scale=0.2, size=(4, spec.nv))
    share = np.array([0.04, 0.02, 0.02])
    c, low, up = moment_rows(spec, BAG_COM_M, u_bar, share)
    du = rng.normal(scale=0.1, size=u_bar.size)
    u = u_bar + du.reshape(u_bar.shape)
    moment = np.cross(BAG_COM_M, u[:, :3])
    # l <= C du <= u  <=>  -share <= c x f <= share, stage by stage.
    np.testing.assert_allclose(c @ du - low, (moment + share).ravel(), atol=1e-15)
    np.testing.assert_allclose(up - c @ du, (share - moment).ravel(), atol=1e-15)
    # No force at all satisfies them.
    zero = -u_bar.ravel()
    zero[np.tile(np.arange(spec.nv) >= 3, 4)] = 0.0
    assert np.all(low <= c @ zero + 1e-15) and np.all(c @ zero <= up + 1e-15)


def _far_reference(dyn, n, distance_m):
    """A reference standing ``distance_m`` away along body -z: the force saturates."""
    x_ref = np.tile(rest_state(dyn.mode.name), (n + 1, 1))
    x_ref[:, 2 if dyn.mode.name == "iss" else 1] = -distance_m
    return x_ref


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_rti_fixed_point_with_active_moment_rows_equals_ipopt(mode, dynamics, tracking_models):
    dyn = dynamics[mode]
    theta = ISS_THETA if mode == "iss" else GRANITE_THETA
    settings = dataclasses.replace(SHORT, moment_torque_share=0.5)
    rti = RtiController(dyn, settings, LIMITS, tracking_models[mode])
    ipopt = IpoptController(dyn, settings, LIMITS, tracking_models[mode], tol=1e-10)
    n = SHORT.horizon_steps
    x0, x_ref = rest_state(mode), _far_reference(dyn, n, 0.5)
    u_ref = np.zeros((n, dyn.nu))
    u_rti, iterations = rti.solve_converged(x0, x_ref, u_ref, theta)
    step = ipopt.step(x0, x_ref, u_ref, theta)
    assert step.status is ControlStatus.SOLVED and iterations < 50
    spec = dyn.mode
    moment = u_rti[:, : spec.n_lin] @ moment_matrix(spec, theta[1 : 1 + spec.n_lin]).T
    share = settings.moment_torque_share * rti.u_max[spec.n_lin :]
    assert np.all(np.abs(moment) <= share + 1e-9)
    assert np.isclose(np.abs(moment), share, atol=1e-9).any()  # the rows bind here
    np.testing.assert_allclose(u_rti, step.u_sequence, atol=1e-5 * rti.u_max.max())


def test_in_closed_loop_every_applied_force_keeps_its_moment_bound(dynamics, tracking_models):
    """Pushed along body -z with the bag's CoM 0.15 m behind CM0: the box alone lets the
    force's moment take more than the share; with the rows no applied step does."""
    dyn = dynamics["iss"]
    n, dt = SHORT.horizon_steps, SHORT.dt_s
    worst = {}
    for share in (0.5, None):
        settings = dataclasses.replace(SHORT, moment_torque_share=share)
        ctl = RtiController(dyn, settings, LIMITS, tracking_models["iss"])
        x, peak = rest_state("iss"), 0.0
        x_ref = _far_reference(dyn, n, 2.0)
        for _ in range(40):
            out = ctl.step(x, x_ref, np.zeros((n, dyn.nu)), ISS_THETA)
            assert out.fallback is None
            x = dyn.step_numeric(x, out.u_body, ISS_THETA, dt)
            moment = np.abs(np.cross(BAG_COM_M, out.u_body[:3])) / LIMITS.torque_body_Nm
            peak = max(peak, float(moment.max()))
        worst[share] = peak
    assert worst[0.5] <= 0.5 + 1e-4  # to the QP tolerance (1e-7 N m)
    assert worst[None] > 1.0  # more than the whole torque bound
