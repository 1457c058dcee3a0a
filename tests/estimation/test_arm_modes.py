"""The filter's plant pieces against the truth simulator's: arm-servo modes and actuators."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from rattle6d.estimation.actuation import ActuatorModel
from rattle6d.loop.components import arm_modes, filter_noise
from rattle6d.model.limits import Limits
from rattle6d.sim import SimulatorSettings, TruthSimulator
from rattle6d.sim.actuators import Actuators
from rattle6d.sim.settings import ActuatorSettings


def flex_twist(sim: TruthSimulator) -> np.ndarray:
    """Body twist of CM0 minus the composite body's (from the total momentum), Pinocchio."""
    plant, nb = sim.plant, sim.plant.nv_root
    mass = pin.crba(plant.model, plant.data, sim._q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    composite = np.linalg.solve(mass[:nb, :nb], mass[:nb] @ sim._v)
    axes = list(sim.mode.wrench_axes)
    root = np.zeros(6)
    root[axes] = sim._v[:nb] - composite
    return plant.placement.actInv(pin.Motion(root)).vector[axes]


def test_arm_modes_predict_the_flex_twist_of_the_multibody_plant(iss_robot):
    settings = SimulatorSettings(
        actuators=ActuatorSettings(force_noise_std_N=0.0, torque_noise_std_Nm=0.0)
    )
    noise = filter_noise(settings, Limits(), iss_robot.mode)
    arm = arm_modes(settings, iss_robot, noise)
    arm.set_body(iss_robot.parameters)  # the true payload
    model = ActuatorModel(noise)
    sim = TruthSimulator(iss_robot, settings, seed=0)
    rng = np.random.default_rng(0)
    x, lag = np.zeros(arm.size), np.zeros(6)
    true, predicted = [], []
    for _ in range(20):  # command steps every 0.1 s: they ring the arm
        u = rng.uniform(-1, 1, 6) * np.array([0.6, 0.4, 0.4, 0.06, 0.04, 0.04])
        for _ in range(25):
            sim.step(u, sim.dt_s)
            _, new_lag, k, h, d = model.advance(lag, u, sim.dt_s)
            phi, s1, s2, _ = arm.blocks(k, h, d)
            x = phi @ x + s1 @ u + s2 @ (lag - u)
            lag = new_lag
            true.append(flex_twist(sim))
            predicted.append(arm.C @ x)
    true, predicted = np.array(true), np.array(predicted)
    assert np.abs(true[:, 4]).max() > 1e-3  # the bag's pitch mode: above the sensor noise
    np.testing.assert_allclose(predicted, true, atol=0.03 * np.abs(true).max())
    # the modes: the coupled proximal / distal mode of the arm holding the bag
    freq = np.abs(np.linalg.eigvals(arm.A)) / (2 * np.pi)
    assert 3.0 < freq.min() < 4.0


def test_actuator_model_is_the_simulators_mean_applied_wrench(iss_robot):
    settings = ActuatorSettings(force_noise_std_N=0.0, torque_noise_std_Nm=0.0)
    sim_settings = SimulatorSettings(actuators=settings)
    noise = filter_noise(sim_settings, Limits(), iss_robot.mode)
    model = ActuatorModel(noise)
    plant = Actuators(settings, Limits(), iss_robot.mode, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    lag = np.zeros(6)
    limit = Limits().wrench_bound(iss_robot.mode)
    for steps in (1, 3, 4, 7):
        u = rng.uniform(-1.2, 1.2, 6) * limit  # saturates now and then
        applied = [plant.step(u, 1 / sim_settings.rate_hz) for _ in range(steps)]
        mean, lag, k, _, _ = model.advance(
            lag, np.clip(u, -limit, limit), steps * noise.actuator_period_s
        )
        assert k == steps
        np.testing.assert_allclose(mean, np.mean(applied, axis=0), rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(lag, plant.lagged, rtol=1e-12, atol=1e-15)


def test_nis_window_false_alarms_at_most_its_rate_and_catches_sustained_rejections():
    from scipy.stats import chi2

    from rattle6d.estimation.consistency import NisWindow

    gate = float(chi2.ppf(0.999, 6))
    window = NisWindow(1.0, 6, 0.01, gate)
    rng = np.random.default_rng(3)
    results = []
    for k in range(62 * 3000):  # 3000 windows of 62 consistent NIS at 62.5 Hz
        r = window.add((k + 1) / 62.5, float(rng.chisquare(6)))
        if r is not None:
            results.append(r)
    assert len(results) >= 2900
    assert np.mean(results) < 0.015  # at most the 1 % rate (the cap only lowers sums)
    window = NisWindow(1.0, 6, 1e-6, gate)
    outlier = [window.add((k + 1) / 62.5, 1e6 if k == 30 else 6.0) for k in range(63)]
    assert not any(r for r in outlier if r is not None)  # one outlier: capped at the gate
    sustained = [window.add((64 + k) / 62.5, 1e6 if k % 4 == 0 else 6.0) for k in range(64)]
    assert any(r for r in sustained if r is not None)  # a run of rejections fails
