"""The condensed QP against finite differences of the rollout and of the true cost."""

from __future__ import annotations

import numpy as np
import pytest
from nmpc_helpers import LIMITS, SHORT

from rattle6d.control import RtiController
from rattle6d.control.condensing import prediction_matrix

DT = SHORT.dt_s


def _problem(dyn, seed=0):
    rng = np.random.default_rng(seed)
    if dyn.mode.name == "iss":
        theta = np.array([15.27, 0.01, -0.02, 0.005, 0.3, 0.35, 0.28, 0.01, -0.005, 0.002])
        x0 = dyn.integrate(
            np.r_[0.1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0],
            np.r_[0, 0, 0, 0.3, -0.2, 0.5, 0.01, 0.02, 0, 0.05, 0.01, 0.02],
        )
    else:
        theta = np.array([31.0, 0.01, -0.1, 1.0])
        x0 = np.r_[0.1, 0.2, 0.3, 0.01, 0.02, 0.05]
    n = SHORT.horizon_steps
    x_ref = np.array([dyn.integrate(x0, 0.1 * rng.normal(size=dyn.ndx)) for _ in range(n + 1)])
    u_ref = 0.05 * rng.normal(size=(n, dyn.nu))
    u_guess = 0.05 * rng.normal(size=(n, dyn.nu))
    return theta, x0, x_ref, u_ref, u_guess


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_prediction_matrix_matches_rollout_finite_differences(mode, dynamics, tracking_models):
    dyn = dynamics[mode]
    ctl = RtiController(dyn, SHORT, LIMITS, tracking_models[mode])
    theta, x0, x_ref, _, u_guess = _problem(dyn)
    xs, a, b, _, _ = ctl.linearisation(x0, u_guess, x_ref, theta)
    xs, s = xs.copy(), prediction_matrix(a.copy(), b.copy())
    eps = 1e-6
    n, nu = u_guess.shape
    for j in range(n * nu):
        du = np.zeros(n * nu)
        du[j] = eps
        xp = [x0]
        for k, u in enumerate((u_guess.ravel() + du).reshape(n, nu)):
            xp.append(dyn.step_numeric(xp[-1], u, theta, DT))
            fd = dyn.difference(xs[k + 1], xp[-1]) / eps
            np.testing.assert_allclose(s[k, :, j], fd, atol=2e-6)


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_condensed_gradient_is_the_true_cost_gradient(mode, dynamics, tracking_models):
    dyn = dynamics[mode]
    ctl = RtiController(dyn, SHORT, LIMITS, tracking_models[mode])
    theta, x0, x_ref, u_ref, u_guess = _problem(dyn, seed=1)
    n, nu = u_guess.shape

    def cost(u_flat):
        u = u_flat.reshape(n, nu)
        total = 0.5 * np.sum(ctl.r_diag * (u - u_ref) ** 2)
        x = x0
        for k in range(n):
            x = dyn.step_numeric(x, u[k], theta, DT)
            r = np.asarray(ctl.model.residual(x, x_ref[k + 1])[0]).ravel()
            total += 0.5 * np.sum(ctl.q_stage[k] * r**2)
        return total

    _, h, g, lb, ub, _, _, _ = ctl.build_qp(x0, x_ref, u_ref, theta, u_guess)
    eps = 1e-6
    basis = np.eye(n * nu)
    u0 = u_guess.ravel()
    g_fd = np.array([(cost(u0 + eps * e) - cost(u0 - eps * e)) / (2 * eps) for e in basis])
    np.testing.assert_allclose(g, g_fd, rtol=1e-6, atol=1e-6 * np.abs(g).max())
    # Gauss-Newton Hessian: symmetric, positive definite (R > 0); box around u_guess.
    np.testing.assert_allclose(h, h.T, atol=1e-9 * np.abs(h).max())
    assert np.linalg.eigvalsh(h).min() > 0.99 * ctl.r_diag.min()
    np.testing.assert_allclose(lb + u0, -np.tile(ctl.u_max, n))
    np.testing.assert_allclose(ub + u0, np.tile(ctl.u_max, n))


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_residual_jacobian_matches_finite_differences(mode, dynamics, tracking_models):
    dyn, model = dynamics[mode], tracking_models[mode]
    _, x0, x_ref, _, _ = _problem(dyn, seed=2)
    r0, e = (np.asarray(v) for v in model.residual(x0, x_ref[3]))
    eps = 1e-7
    for j in range(dyn.ndx):
        dx = np.zeros(dyn.ndx)
        dx[j] = eps
        rp = np.asarray(model.residual(dyn.integrate(x0, dx), x_ref[3])[0]).ravel()
        np.testing.assert_allclose((rp - r0.ravel()) / eps, e[:, j], atol=1e-5)


def test_attitude_residual_is_sign_invariant_and_bounded(tracking_models):
    model = tracking_models["iss"]
    x_ref = np.r_[0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0.0]
    angle = 0.4
    x = x_ref.copy()
    x[3:7] = [0, 0, np.sin(angle / 2), np.cos(angle / 2)]
    r_pos = np.asarray(model.residual(x, x_ref)[0]).ravel()
    x_flip = x.copy()
    x_flip[3:7] *= -1
    r_neg = np.asarray(model.residual(x_flip, x_ref)[0]).ravel()
    np.testing.assert_allclose(r_pos, r_neg, atol=1e-15)
    np.testing.assert_allclose(r_pos[3:6], [0, 0, 2 * np.sin(angle / 2)], atol=1e-15)
    x[3:7] = [1, 0, 0, 0]  # 180 degrees: bounded, finite
    assert np.all(np.isfinite(np.asarray(model.residual(x, x_ref)[0])))


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_buffered_condenser_equals_reference_condense(mode, dynamics, tracking_models):
    from rattle6d.control.condensing import condense

    dyn = dynamics[mode]
    ctl = RtiController(dyn, SHORT, LIMITS, tracking_models[mode])
    theta, x0, x_ref, u_ref, u_guess = _problem(dyn, seed=3)
    _, a, b, r, e = ctl.linearisation(x0, u_guess, x_ref, theta)
    du_ref = np.ravel(u_guess - u_ref)
    h_ref, g_ref = condense(a, b, e, r, ctl._q_sqrt, ctl._r_tiled, du_ref)
    for _ in range(2):  # buffers reused
        h, g = ctl.condenser(a, b, e, r, du_ref)
        np.testing.assert_allclose(h, h_ref, rtol=1e-12, atol=1e-12 * np.abs(h_ref).max())
        np.testing.assert_allclose(g, g_ref, rtol=1e-12, atol=1e-12 * np.abs(g_ref).max())


def test_vm_and_compiled_stage_functions_agree(dynamics, tracking_models):
    from rattle6d.control import TrackingModel

    dyn = dynamics["iss"]
    compiled = tracking_models["iss"]
    vm = TrackingModel(dyn, compile=False)
    assert compiled.compiled and not vm.compiled
    theta, x0, x_ref, _, u_guess = _problem(dyn, seed=6)
    pairs = zip(
        compiled.stage(x0, u_guess[0], theta, DT), vm.stage(x0, u_guess[0], theta, DT), strict=True
    )
    for a, b in pairs:  # compiled without fused multiply-adds: the VM's bits
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    for a, b in zip(compiled.residual(x0, x_ref[1]), vm.residual(x0, x_ref[1]), strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_speed_rows_are_the_first_order_speed_of_each_stage(mode, dynamics, tracking_models):
    """``C du + |v_k|`` is the speed of stage k after ``du``, to first order (FD)."""
    dyn = dynamics[mode]
    ctl = RtiController(dyn, SHORT, LIMITS, tracking_models[mode])
    theta, x0, x_ref, u_ref, u_guess = _problem(dyn, seed=3)
    xs, _, _, _, _, c, _, upper = ctl.build_qp(x0, x_ref, u_ref, theta, u_guess)
    c, upper = c[: SHORT.horizon_steps], upper[: SHORT.horizon_steps]  # the speed rows
    vel = dyn.mode.velocity
    speed = np.linalg.norm(xs[1:, vel], axis=1)
    assert c.shape == (SHORT.horizon_steps, u_guess.size)
    # The bound is the limit (the start is slower than it) minus the predicted speed.
    assert np.linalg.norm(x0[vel]) < LIMITS.velocity_mps
    np.testing.assert_allclose(upper, LIMITS.velocity_mps - speed)
    du = 1e-6 * np.random.default_rng(0).normal(size=u_guess.size)
    x, moved = x0, []
    for u in (u_guess.ravel() + du).reshape(u_guess.shape):
        x = dyn.step_numeric(x, u, theta, DT)
        moved.append(np.linalg.norm(x[vel]))
    np.testing.assert_allclose(speed + c @ du, moved, atol=1e-11)
