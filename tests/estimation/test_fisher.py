import numpy as np
import pytest

from rattle6d.estimation.coordinates import ParameterCoordinates
from rattle6d.estimation.crlb import crlb, efficiency
from rattle6d.estimation.fisher import FisherModel, fisher_information, twist_of_states
from rattle6d.exceptions import EstimationError
from rattle6d.model.mode import NAMES_6DOF
from rattle6d.model.parameters import InertialParameters
from rattle6d.sim import IDEAL
from rattle6d.sim.excitation import Multisine


def rollout(model, v0, wrenches, eta, dt):
    vs = [v0]
    for k in range(wrenches.shape[1]):
        vs.append(model.step(vs[-1], wrenches[:, k], eta, dt))
    return np.array(vs).T


@pytest.mark.parametrize("robot_name", ["granite_robot", "iss_robot"])
def test_sensitivities_match_finite_differences(robot_name, request):
    robot = request.getfixturevalue(robot_name)
    names = NAMES_6DOF if robot.mode.name == "iss" else ("m", "cx", "cy", "Izz")
    c = ParameterCoordinates(robot.mode, names, robot.parameters)
    fm = FisherModel(c, (0.001, 0.001))
    eta = c.from_parameters(robot.parameters)
    exc = Multisine((0.3,) * (fm.nu - 1) + (0.03,))
    dt, n = 0.1, 40
    wrenches = np.array([exc(k * dt) for k in range(n)]).T
    v0 = np.r_[np.zeros(fm.nv - 1), 0.1]
    twists = rollout(fm.model, v0, wrenches, eta, dt)
    sens = np.zeros((fm.nv, fm.np_))
    for k in range(n):
        sens = np.asarray(fm.sensitivity_step(twists[:, k], wrenches[:, k], eta, dt, sens))
    h = 1e-6
    fd = np.zeros_like(sens)
    for j in range(fm.np_):
        e = np.zeros(fm.np_)
        e[j] = h
        fd[:, j] = (
            rollout(fm.model, v0, wrenches, eta + e, dt)[:, -1]
            - rollout(fm.model, v0, wrenches, eta - e, dt)[:, -1]
        ) / (2 * h)
    np.testing.assert_allclose(sens, fd, rtol=1e-5, atol=1e-8)
    # symbolic whole-trajectory Function == numeric wrapper
    prior = np.eye(fm.np_)
    f_sym = np.asarray(fm.trajectory_function(n)(twists, wrenches, eta, dt, prior))
    f_num = fisher_information(fm, twists, wrenches, eta, dt, prior)
    np.testing.assert_allclose(f_sym, f_num, rtol=1e-10, atol=1e-10)


def test_fim_closed_form_for_linear_mass_case(granite_robot):
    # Pure translation, mass only: v_k = (dt / m) sum_j f_j, so with eta = log m
    # S_k = d v_k / d log m = -v_k and F = sum_k v_k^T W v_k.
    c = ParameterCoordinates("granite", ("m",), granite_robot.parameters)
    fm = FisherModel(c, (0.002, 0.001))
    eta = c.from_parameters(granite_robot.parameters)
    m = granite_robot.parameters.mass_kg
    rng = np.random.default_rng(0)
    dt, n = 0.1, 50
    wrenches = np.vstack([rng.uniform(-0.3, 0.3, (2, n)), np.zeros((1, n))])
    v = np.hstack([np.zeros((3, 1)), np.cumsum(wrenches, axis=1) * dt / m])
    v[2] = 0.0
    # the CoM offset couples translation to rotation: keep it out of this test
    c0 = ParameterCoordinates(
        "granite",
        ("m",),
        InertialParameters(m, np.zeros(3), granite_robot.parameters.inertia_com_kgm2),
    )
    fm0 = FisherModel(c0, (0.002, 0.001))
    f = fisher_information(fm0, v, wrenches, c0.from_parameters(c0.reference), dt)
    w = np.array([1 / 0.002**2, 1 / 0.002**2, 1 / 0.001**2])
    closed = sum(float(v[:, k] @ (w * v[:, k])) for k in range(1, n + 1))
    assert f[0, 0] == pytest.approx(closed, rel=1e-10)
    assert fm.np_ == 1 and eta.shape == (1,)


def test_crlb_bounds_ekf_covariance_and_efficiency(granite_robot, ekf_runner):
    from dataclasses import replace

    from rattle6d.estimation.settings import EkfSettings

    # the plant is ideal: give the filter (almost) no twist process noise, as the FIM has none
    base = EkfSettings(
        prior_std={"m": 3.0, "cx": 0.02, "cy": 0.02, "Izz": 0.1}, twist_noise_density=(1e-9, 1e-9)
    )
    settings = replace(IDEAL)
    ekf, _sim, log = ekf_runner(
        granite_robot, settings, granite_robot.parameters, 40.0, seed=3, base=base, log=True
    )
    c = ekf.coordinates
    fm = FisherModel(
        c, (settings.sensors.velocity_noise_std_mps, settings.sensors.angular_rate_noise_std_radps)
    )
    # stages between consecutive measurements, linearised along the true twists
    twists = np.vstack([sim_initial_twist(log), log["twist"]]).T
    info = fisher_information(
        fm,
        twists,
        log["u"].T,
        c.from_parameters(granite_robot.parameters),
        log["dt"],
        prior_information=np.linalg.inv(ekf.prior_covariance),
        initial_twist_information=np.linalg.inv(ekf.R),
    )
    bound = crlb(info)
    p = ekf.parameter_covariance
    assert np.all(np.diag(p) >= 0.9 * np.diag(bound))
    eff = efficiency(p, bound, c.coordinate_names)
    assert 0.9 <= eff.total <= 1.3
    # ignoring the unknown initial twist gives a smaller (still valid) bound
    loose = crlb(
        fisher_information(
            fm,
            twists,
            log["u"].T,
            c.from_parameters(granite_robot.parameters),
            log["dt"],
            prior_information=np.linalg.inv(ekf.prior_covariance),
        )
    )
    assert np.all(np.diag(loose) <= np.diag(bound) * (1 + 1e-9))
    assert set(eff.as_dict()) == {*c.coordinate_names, "total"}


def sim_initial_twist(log):
    # the run starts at rest
    return np.zeros(log["twist"].shape[1])


def test_crlb_refuses_singular_information():
    with pytest.raises(EstimationError, match="not positive definite"):
        crlb(np.diag([1.0, 0.0]))


def test_twist_rows_of_states():
    x = np.arange(13.0)
    np.testing.assert_array_equal(twist_of_states("iss", x[:, None]).ravel(), x[7:13])
    xs = np.arange(12.0).reshape(2, 6)
    np.testing.assert_array_equal(twist_of_states("granite", xs), xs.T[3:6])


def test_posterior_crlb_includes_process_noise(granite_robot, ekf_runner):
    from rattle6d.estimation.crlb import posterior_crlb
    from rattle6d.sim import SimulatorSettings

    truth = granite_robot.parameters
    settings = SimulatorSettings()  # actuator noise: process noise the sensor-only FIM ignores
    prior = InertialParameters(
        truth.mass_kg * 0.9, truth.com_body_m * 0.5, truth.inertia_com_kgm2 * 0.9
    )
    ekf, _sim, log = ekf_runner(granite_robot, settings, prior, 30.0, seed=2, log=True)
    twists = np.vstack([np.zeros(3), log["twist"]])
    post = posterior_crlb(
        "granite", prior, ekf.settings, ekf.noise, twists, log["u"], log["dt"], truth
    )
    eff = efficiency(ekf.parameter_covariance, post, ekf.coordinates.coordinate_names)
    assert 0.9 <= eff.total <= 1.15  # the EKF is (near) efficient for its noise model
    fm = FisherModel(ekf.coordinates, (0.001, 0.001))
    sensor_only = crlb(
        fisher_information(
            fm,
            twists.T,
            log["u"].T,
            ekf.coordinates.from_parameters(truth),
            log["dt"],
            prior_information=np.linalg.inv(ekf.prior_covariance),
            initial_twist_information=np.linalg.inv(ekf.R),
        )
    )
    assert np.all(np.diag(post) >= np.diag(sensor_only) * (1 - 1e-6))
