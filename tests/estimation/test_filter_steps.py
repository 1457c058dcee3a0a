"""The compiled EKF steps against the same equations written out in numpy."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from rattle6d.estimation.ekf import ParameterEkf
from rattle6d.estimation.filter_steps import FilterSteps
from rattle6d.estimation.settings import EkfSettings
from rattle6d.loop.components import arm_modes, filter_noise
from rattle6d.model.limits import Limits
from rattle6d.sim import SimulatorSettings


def _filter(robot, compile=True, rigid=False) -> ParameterEkf:
    sim = SimulatorSettings()
    noise = filter_noise(sim, Limits(), robot.mode)
    arm = None if rigid else arm_modes(sim, robot, noise)
    settings = EkfSettings(compile=compile)
    return ParameterEkf(robot.mode, robot.parameters, settings, noise, arm=arm)


def _random_state(ekf: ParameterEkf, rng) -> None:
    """A state and a dense, positive-definite covariance with every block coupled."""
    ekf.update(np.zeros(ekf.nv))  # initialised
    ekf.z = ekf.z + 0.01 * rng.standard_normal(ekf.n)
    scale = np.diag(np.sqrt(np.diag(ekf.P) + 1e-8))
    root = scale @ (np.eye(ekf.n) + 0.3 * rng.random((ekf.n, ekf.n)))
    ekf.P = root @ root.T / ekf.n


def _reference_prediction(ekf: ParameterEkf, wrench, dt_s):
    """Paper eq. (1) linearised: the transition and noise of the module docstring, in numpy."""
    nv, np_, nf = ekf.nv, ekf.np_, ekf.nf
    p = nv + np_
    u, _, k, h, decay = ekf.actuators.advance(ekf._lag, wrench, dt_s)
    v_next, a, b, g = ekf.model.jacobians(ekf.z[:nv], u, ekf.eta, dt_s)
    wvar = ekf.wrench_var + (ekf.noise.multiplicative_std * u) ** 2
    b = b / k
    f, q = np.eye(ekf.n), np.zeros((ekf.n, ekf.n))
    f[:nv, :nv], f[:nv, nv:p] = a, g
    q[:nv, :nv] = (b * wvar) @ b.T * k + np.diag(ekf.twist_density_var * dt_s)
    q[nv:p, nv:p] = ekf.walk_rate * dt_s
    z = ekf.z.copy()
    z[:nv] = v_next
    if nf:
        phi, s1, s2, stacked = ekf.arm.blocks(k, h, decay)
        f[p:, p:] = phi
        q[:nv, p:] = (b * wvar) @ s1.T
        q[p:, :nv] = q[:nv, p:].T
        q[p:, p:] = ekf.arm.noise_covariance(stacked, wvar)
        z[p:] = phi @ ekf.z[p:] + s1 @ wrench + s2 @ (ekf._lag - wrench)
    return z, f @ ekf.P @ f.T + q


def _reference_correction(ekf: ParameterEkf, y):
    """Kalman update in Joseph form, with the inverse of S."""
    h = ekf._h
    s = h @ ekf.P @ h.T + ekf.R
    gain = ekf.P @ h.T @ np.linalg.inv(s)
    innov = y - h @ ekf.z
    ikh = np.eye(ekf.n) - gain @ h
    cov = ikh @ ekf.P @ ikh.T + gain @ ekf.R @ gain.T
    nis = innov @ np.linalg.solve(s, innov)
    return ekf.z + gain @ innov, cov, nis, np.linalg.slogdet(s)[1]


@pytest.mark.parametrize(
    ("robot_name", "rigid"), [("iss_robot", False), ("granite_robot", False), ("iss_robot", True)]
)
def test_compiled_steps_are_the_filter_equations(robot_name, rigid, request):
    robot = request.getfixturevalue(robot_name)
    ekf = _filter(robot, rigid=rigid)
    assert ekf.steps.compiled
    assert (ekf.nf == 0) == rigid
    rng = np.random.default_rng(4)
    _random_state(ekf, rng)
    wrench = 0.2 * rng.standard_normal(ekf.nv)
    ekf._lag = 0.1 * rng.standard_normal(ekf.nv)
    z_ref, p_ref = _reference_prediction(ekf, wrench, 0.016)
    assert ekf.propagate(wrench, 0.016)
    np.testing.assert_allclose(ekf.z, z_ref, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(ekf.P, p_ref, rtol=1e-9, atol=1e-12 * np.abs(p_ref).max())
    assert np.array_equal(ekf.P, ekf.P.T)  # symmetric by construction

    y = ekf._h @ ekf.z + np.sqrt(ekf.meas_var) * rng.standard_normal(ekf.nv)
    z_ref, p_ref, nis_ref, logdet_ref = _reference_correction(ekf, y)
    report = ekf.correct(y)
    assert report.status == "updated"
    np.testing.assert_allclose(report.nis, nis_ref, rtol=1e-9)
    np.testing.assert_allclose(ekf._logdet, logdet_ref, rtol=1e-10)
    np.testing.assert_allclose(ekf.z, z_ref, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(ekf.P, p_ref, rtol=1e-7, atol=1e-10 * np.abs(p_ref).max())
    assert np.array_equal(ekf.P, ekf.P.T)


@pytest.mark.parametrize("robot_name", ["iss_robot", "granite_robot"])
def test_compiled_and_virtual_machine_steps_give_the_same_bits(robot_name, request):
    robot = request.getfixturevalue(robot_name)
    runs = []
    for compile in (True, False):
        ekf = _filter(robot, compile=compile)
        assert ekf.steps.compiled is compile
        rng = np.random.default_rng(7)
        _random_state(ekf, rng)
        for _ in range(5):
            ekf.predict(0.2 * rng.standard_normal(ekf.nv), 0.016)
            ekf.update(ekf.twist + 1e-3 * rng.standard_normal(ekf.nv))
        runs.append((ekf.z.copy(), ekf.P.copy()))
    assert np.array_equal(runs[0][0], runs[1][0])
    assert np.array_equal(runs[0][1], runs[1][1])


def test_an_indefinite_covariance_gives_no_nis_and_is_repaired(granite_robot):
    ekf = _filter(granite_robot)
    _random_state(ekf, np.random.default_rng(1))
    ekf.P[: ekf.nv, : ekf.nv] = -np.eye(ekf.nv)  # S = -I + R: no Cholesky factor
    nis = ekf._corrected(ekf.twist)[1]
    assert not np.isfinite(nis)
    report = ekf.correct(ekf.twist + 1e-4)
    assert ekf.counters.repaired_covariance == 1
    assert report.status == "updated"
    assert np.all(np.linalg.eigvalsh(ekf.P) > 0)


def test_the_arm_noise_columns_give_the_noise_covariance(iss_robot):
    ekf = _filter(iss_robot)
    k, h = ekf.arm.steps(0.016)
    decay = ekf.actuators.decay(h)
    _, _, _, stacked = ekf.arm.blocks(k, h, decay)
    *_, w = ekf.arm.transition(k, h, decay)
    wvar = np.random.default_rng(2).random(ekf.nv)
    covariance = (w @ wvar).reshape(ekf.nf, ekf.nf, order="F")
    np.testing.assert_allclose(covariance, ekf.arm.noise_covariance(stacked, wvar), rtol=1e-12)
    assert ekf.arm.transition(k, h, decay) is ekf.arm.transition(k, h, decay)  # cached


def test_a_second_filter_loads_the_stored_steps_without_building_them(iss_robot, monkeypatch):
    first = _filter(iss_robot)
    assert first.steps.compiled

    def no_graph(self):
        raise AssertionError("the steps were built again")

    monkeypatch.setattr(FilterSteps, "_functions", no_graph)
    second = _filter(iss_robot)
    assert second.steps.compiled


def test_the_estimate_is_the_delta_method_of_the_coordinates(iss_robot):
    ekf = _filter(iss_robot)
    _random_state(ekf, np.random.default_rng(3))
    est = ekf.estimate()
    jac = ekf.coordinates.named_jacobian(ekf.eta)
    np.testing.assert_allclose(est.named, ekf.coordinates.to_named(ekf.eta), rtol=1e-14)
    std = np.sqrt(np.diag(jac @ ekf.parameter_covariance @ jac.T))
    np.testing.assert_allclose(est.named_std, std, rtol=1e-12)
    body = ekf.coordinates.to_parameters(ekf.eta)
    assert est.parameters.mass_kg == body.mass_kg
    np.testing.assert_array_equal(est.parameters.inertia_com_kgm2, body.inertia_com_kgm2)
    copy = pickle.loads(pickle.dumps(ekf.estimate()))  # e.g. to a campaign worker's parent
    assert copy.body_of is None
    np.testing.assert_array_equal(copy.parameters.com_body_m, body.com_body_m)
    np.testing.assert_array_equal(copy.named_std, est.named_std)
