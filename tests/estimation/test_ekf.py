from dataclasses import replace
from dataclasses import replace as _replace

import numpy as np
import pytest
from conftest import default_noise
from scipy.stats import chi2

from rattle6d.estimation.ekf import ParameterEkf
from rattle6d.estimation.settings import EkfSettings, NoiseModel
from rattle6d.exceptions import EstimationError, SettingsError
from rattle6d.model.parameters import InertialParameters
from rattle6d.sim import IDEAL, PayloadChange, SensorSettings, SimulatorSettings


def rough_prior(truth: InertialParameters, mass=0.7, inertia=0.6) -> InertialParameters:
    """The kind of prior a robot has: wrong mass, no CoM offset, wrong moments."""
    n = truth.named()
    return InertialParameters.from_named(np.r_[n[0] * mass, 0, 0, 0, n[4:7] * inertia, 0, 0, 0])


def test_granite_payload_converges_on_truth_simulator(granite_robot, ekf_runner):
    truth = granite_robot.parameters
    # full-fidelity plant: flexible arm, actuator lag and noise, sensor noise
    ekf, _, _ = ekf_runner(granite_robot, SimulatorSettings(), rough_prior(truth), 60.0, seed=1)
    est = ekf.estimate().parameters
    assert abs(est.mass_kg / truth.mass_kg - 1) < 0.02
    assert abs(est.inertia_com_kgm2[2, 2] / truth.inertia_com_kgm2[2, 2] - 1) < 0.05
    assert np.all(np.abs(est.com_body_m[:2] - truth.com_body_m[:2]) < 0.01)
    assert ekf.counters.repaired_covariance == 0


def test_iss_cargo_converges_on_truth_simulator(iss_robot, ekf_runner):
    truth = iss_robot.parameters
    prior = rough_prior(truth, mass=0.8, inertia=0.7)
    ekf, _, _ = ekf_runner(iss_robot, SimulatorSettings(), prior, 60.0, seed=3)
    est = ekf.estimate().parameters
    assert abs(est.mass_kg / truth.mass_kg - 1) < 0.02
    np.testing.assert_allclose(
        np.diag(est.inertia_com_kgm2), np.diag(truth.inertia_com_kgm2), rtol=0.05
    )


def test_average_nees_is_consistent_over_20_seeds(granite_robot, ekf_runner):
    truth = granite_robot.parameters
    base = EkfSettings(prior_std={"m": 3.0, "cx": 0.02, "cy": 0.02, "Izz": 0.1})
    settings = IDEAL  # the filter's model matches the plant (sensor noise only)
    nees = []
    for seed in range(20):
        probe = ParameterEkf("granite", truth, base, default_noise("granite"))
        rng = np.random.default_rng(1000 + seed)
        eta0 = probe.coordinates.from_parameters(truth) + np.linalg.cholesky(
            probe.prior_covariance
        ) @ rng.standard_normal(probe.np_)
        prior = probe.coordinates.to_parameters(eta0)
        ekf, _, _ = ekf_runner(granite_robot, settings, prior, 15.0, seed=seed, base=base)
        nees.append(ekf.nees(truth))
    n, p = len(nees), 4
    lo, hi = chi2.ppf(0.025, n * p) / n, chi2.ppf(0.975, n * p) / n
    assert lo <= np.mean(nees) <= hi, (np.mean(nees), lo, hi)


def test_nan_missing_and_dropouts_are_skipped(granite_robot, ekf_runner):
    truth = granite_robot.parameters
    settings = replace(SimulatorSettings(), sensors=SensorSettings(dropout_probability=0.3))

    def corrupt(k, twist):
        if k % 17 == 0:
            twist[1] = np.nan
        return twist

    ekf, _, _ = ekf_runner(
        granite_robot, settings, rough_prior(truth), 40.0, seed=2, corrupt=corrupt
    )
    c = ekf.counters
    assert c.skipped_missing > 0.3 * (c.updates + c.skipped_missing)
    est = ekf.estimate().parameters
    assert abs(est.mass_kg / truth.mass_kg - 1) < 0.02
    assert ekf.update(None).status == "missing"
    assert ekf.update(np.array([np.inf, 0, 0])).status == "missing"
    assert ekf.update(np.zeros(5)).status == "missing"
    assert not ekf.predict(np.array([np.nan, 0, 0]), 0.016)
    assert not ekf.predict(np.zeros(3), -1.0)
    assert ekf.counters.refused_predictions == 2


def test_outliers_are_gated_and_counted(granite_robot, ekf_runner):
    truth = granite_robot.parameters

    def corrupt(k, twist):
        if k % 50 == 25:
            twist[0] += 0.5  # 500 sigma
        return twist

    ekf, _, log = ekf_runner(
        granite_robot,
        SimulatorSettings(),
        rough_prior(truth),
        40.0,
        seed=4,
        corrupt=corrupt,
        log=True,
    )
    n_outliers = len(range(25, len(log["status"]), 50))
    assert ekf.counters.rejected_outliers >= n_outliers
    assert all(log["status"][k] == "rejected" for k in range(25, len(log["status"]), 50))
    assert ekf.counters.resynchronised == 0
    est = ekf.estimate().parameters
    assert abs(est.mass_kg / truth.mass_kg - 1) < 0.02


def test_payload_release_relearned_after_reinflation(granite_robot, ekf_runner):
    truth_before = granite_robot.parameters
    release = replace(
        granite_robot.spec, attachments=granite_robot.spec.attachments[:1], payload=None
    )
    settings = SimulatorSettings(payload_changes=(PayloadChange(30.0, release),))
    errors, detected = {}, {}
    # told: the loop reinflates; detected: the consistency test must find the change;
    # neither: the test is off and nobody tells the filter
    for case in ("told", "detected", "neither"):
        base = EkfSettings(consistency_window_s=None if case == "neither" else 1.0)
        ekf, sim, _ = ekf_runner(
            granite_robot, settings, rough_prior(truth_before), 30.0, seed=5, base=base
        )
        assert abs(ekf.estimate().parameters.mass_kg / truth_before.mass_kg - 1) < 0.02
        assert ekf.counters.consistency_reinflations == 0  # no false alarm before the change
        if case == "told":  # the loop is told the payload changed
            ekf.reinflate()
        # continue on the plant after the change (the released robot)
        after = sim._robots[1]
        ekf, _, _ = ekf_runner(after, SimulatorSettings(), None, 20.0, seed=6, ekf=ekf)
        errors[case] = abs(ekf.estimate().parameters.mass_kg / after.parameters.mass_kg - 1)
        detected[case] = ekf.counters.consistency_reinflations
        assert ekf.counters.reinflations == int(case == "told")
    assert errors["told"] < 0.02 and errors["detected"] < 0.02
    assert detected["detected"] >= 1 and detected["neither"] == 0
    assert errors["neither"] > 2 * errors["told"]  # without either it learns far slower


def test_broken_covariance_is_repaired_not_raised(granite_robot):
    ekf = ParameterEkf("granite", granite_robot.parameters, EkfSettings(), default_noise("granite"))
    ekf.update(np.zeros(3))
    ekf.P[4, 4] = -1.0  # lost positive definiteness
    ekf.predict(np.array([0.1, 0.0, 0.0]), 0.016)
    rep = ekf.update(np.array([1e-4, 0.0, 0.0]))
    assert rep.status == "updated"
    assert ekf.counters.repaired_covariance >= 1
    np.linalg.cholesky(ekf.P)
    ekf.P[:] = np.nan
    ekf.update(np.zeros(3))
    assert np.all(np.isfinite(ekf.P))


def test_estimate_is_always_physical_even_with_wild_data(granite_robot):
    ekf = ParameterEkf(
        "granite", granite_robot.parameters, EkfSettings(chi2_gate=1e12), default_noise("granite")
    )  # no gating: take everything
    rng = np.random.default_rng(0)
    ekf.update(np.zeros(3))
    for _ in range(300):
        ekf.predict(rng.uniform(-0.4, 0.4, 3), 0.016)
        ekf.update(rng.normal(scale=0.5, size=3))
    est = ekf.estimate()
    assert est.parameters.mass_kg > 0 and est.named[3] > 0
    assert ekf.counters.repaired_covariance == 0 or np.all(np.isfinite(ekf.P))


def test_settings_errors_are_one_line(granite_robot):
    noise = default_noise("granite")
    with pytest.raises(SettingsError, match=r"twist_std\[0\] must be > 0"):
        _replace(noise, twist_std=(0.0, 0.001))
    with pytest.raises(SettingsError, match=r"prior_std.mass is not allowed here \(allowed: m, "):
        EkfSettings(prior_std={"mass": 1.0})
    with pytest.raises(EstimationError, match="'cz' has a prior or random walk but is not"):
        ParameterEkf("granite", granite_robot.parameters, EkfSettings(prior_std={"cz": 1.0}), noise)
    with pytest.raises(EstimationError, match="wrench_limit"):
        ParameterEkf(
            "granite", granite_robot.parameters, EkfSettings(), _replace(noise, wrench_limit=(1.0,))
        )
    assert isinstance(noise, NoiseModel)
