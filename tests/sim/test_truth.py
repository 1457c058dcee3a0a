from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from rattle6d.exceptions import ScenarioError, SettingsError
from rattle6d.model.spec import URDF_DIR, RobotSpec
from rattle6d.sim import (
    IDEAL,
    ActuatorSettings,
    PayloadChange,
    SensorSettings,
    SimulatorSettings,
    TruthSimulator,
)
from rattle6d.sim.multibody import MultibodyPlant

NOISELESS = SensorSettings(
    position_noise_std_m=0,
    attitude_noise_std_rad=0,
    velocity_noise_std_mps=0,
    angular_rate_noise_std_radps=0,
)


def spinning_state(mode):
    if mode == "iss":
        q = pin.Quaternion(pin.exp3(np.array([0.3, -0.2, 0.5]))).coeffs()
        return np.r_[1.0, -2.0, 0.5, q, 0.02, -0.01, 0.03, 0.2, -0.3, 0.25]
    return np.array([0.1, -0.2, 0.7, 0.02, -0.03, 0.3])


@pytest.mark.parametrize("robot_name", ["granite_robot", "iss_robot"])
def test_locked_plant_reproduces_aba_of_composite(robot_name, request):
    robot = request.getfixturevalue(robot_name)
    plant = MultibodyPlant(robot, None, 0.7)
    rng = np.random.default_rng(0)
    x = spinning_state(robot.mode.name)
    q, v = plant.from_cm0_state(x)
    np.testing.assert_allclose(plant.cm0_state(q, v), x, atol=1e-12)
    nv = 6 if robot.mode.name == "iss" else 3
    wrench = rng.normal(size=nv) * 0.2
    a_root = plant.acceleration(q, v, plant.root_force_from_cm0(wrench))
    model = robot.model
    from rattle6d.dynamics.state import state_to_pin

    qc, vc = state_to_pin(robot.mode, x)
    a_ref = pin.aba(model, model.createData(), qc, vc, wrench)
    np.testing.assert_allclose(plant.cm0_acceleration(a_root), a_ref, atol=1e-12)


@pytest.mark.parametrize("robot_name", ["granite_robot", "iss_robot"])
def test_locked_simulator_matches_rigid_body_rk4(robot_name, request):
    robot = request.getfixturevalue(robot_name)
    settings = replace(IDEAL, sensors=NOISELESS)
    sim = TruthSimulator(robot, settings, seed=0)
    x0 = spinning_state(robot.mode.name)
    sim.reset(x0)
    nv = 6 if robot.mode.name == "iss" else 3
    wrench = np.linspace(-0.02, 0.03, nv)
    sim.step(wrench, 0.2)
    # Independent reference: RK4 of pin.aba on the one-body composite model at CM0.
    from rattle6d.dynamics.state import state_from_pin, state_to_pin

    model = robot.model
    data = model.createData()
    q, v = state_to_pin(robot.mode, x0)
    dt = sim.dt_s
    for _ in range(round(0.2 / dt)):

        def acc(qq, vv):
            return pin.aba(model, data, qq, vv, wrench)

        a1 = acc(q, v)
        v2 = v + dt / 2 * a1
        a2 = acc(pin.integrate(model, q, dt / 2 * v), v2)
        v3 = v + dt / 2 * a2
        a3 = acc(pin.integrate(model, q, dt / 2 * v2), v3)
        v4 = v + dt * a3
        a4 = acc(pin.integrate(model, q, dt * v3), v4)
        q = pin.integrate(model, q, dt / 6 * (v + 2 * v2 + 2 * v3 + v4))
        v = v + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    x_ref = state_from_pin(robot.mode, q, v)
    # Rigid-body RK4 about CM0 vs about the root link differ only at O(dt^5).
    np.testing.assert_allclose(sim.state, x_ref, atol=1e-9)


def test_free_flight_conserves_momentum_with_flexible_arm(iss_robot):
    settings = SimulatorSettings(
        arm_servo_frequency_hz=20.0,
        actuators=ActuatorSettings(
            time_constant_s=0.0, force_noise_std_N=0.0, torque_noise_std_Nm=0.0
        ),
        sensors=NOISELESS,
    )
    sim = TruthSimulator(iss_robot, settings, seed=0)
    sim.reset(spinning_state("iss"))
    plant = sim.plant

    def momentum():
        q, v = sim._q, sim._v
        h = pin.computeCentroidalMomentum(plant.model, plant.data, q, v)
        com = pin.centerOfMass(plant.model, plant.data, q)
        return h.linear.copy(), h.angular.copy(), com.copy()

    lin0, ang0, com0 = momentum()
    sim.step(np.zeros(6), 4.0)
    lin1, ang1, com1 = momentum()
    assert np.linalg.norm(sim.arm_deflection_rad) > 1e-6  # the arm did flex
    # RK4 on the manifold: conserved to integration accuracy (~1e-7 relative over 4 s)
    np.testing.assert_allclose(lin1, lin0, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(ang1, ang0, rtol=1e-6, atol=1e-9)
    # the centre of mass moves in a straight line
    np.testing.assert_allclose(
        com1, com0 + lin0 / pin.computeTotalMass(plant.model) * 4.0, atol=1e-6
    )


def test_runs_are_reproducible_bit_for_bit(granite_robot):
    settings = SimulatorSettings(sensors=SensorSettings(dropout_probability=0.1))
    out = []
    for _ in range(2):
        sim = TruthSimulator(granite_robot, settings, seed=7)
        sim.reset(np.zeros(6))
        ms = sim.step(np.array([0.1, -0.2, 0.01]), 1.0)
        out.append((np.array([m.state for m in ms]), sim.state))
    assert np.array_equal(out[0][0], out[1][0], equal_nan=True)
    assert np.array_equal(out[0][1], out[1][1])
    sim = TruthSimulator(granite_robot, settings, seed=8)
    sim.reset(np.zeros(6))
    ms = sim.step(np.array([0.1, -0.2, 0.01]), 1.0)
    assert not np.array_equal(np.array([m.state for m in ms]), out[0][0], equal_nan=True)


def test_sensor_rate_noise_and_dropouts(granite_robot):
    settings = SimulatorSettings(
        sensors=SensorSettings(dropout_probability=0.2, velocity_noise_std_mps=0.01)
    )
    sim = TruthSimulator(granite_robot, settings, seed=1)
    sim.reset(np.zeros(6))
    ms = sim.step(np.zeros(3), 16.0)
    assert len(ms) == 1000  # 62.5 Hz
    np.testing.assert_allclose(np.diff([m.time_s for m in ms]), 0.016, atol=1e-12)
    lost = [m for m in ms if not m.valid]
    assert 150 < len(lost) < 250
    assert all(np.all(np.isnan(m.state)) for m in lost)
    vx = np.array([m.twist_body[0] for m in ms if m.valid])
    assert 0.008 < np.std(vx) < 0.012  # noise of the given std (robot nearly at rest)


def test_actuator_saturation_and_lag(granite_robot):
    settings = SimulatorSettings(
        arm_servo_frequency_hz=None,
        sensors=NOISELESS,
        actuators=ActuatorSettings(
            time_constant_s=0.1, force_noise_std_N=0.0, torque_noise_std_Nm=0.0
        ),
    )
    sim = TruthSimulator(granite_robot, settings, seed=0)
    sim.reset(np.zeros(6))
    sim.step(np.array([5.0, 0.0, 0.0]), 0.1)  # far above the 0.85 N limit
    applied = sim.applied_wrench_body
    assert sim.stats.saturated_steps == 1
    # first-order lag: 1 - exp(-t/tau) of the saturated value after t = tau
    np.testing.assert_allclose(applied[0], 0.85 * (1 - np.exp(-1.0)), rtol=1e-9)
    sim.step(np.array([np.nan, 0, 0]), 0.1)  # bad command -> zero, counted, no crash
    assert sim.stats.invalid_commands == 1


def test_payload_change_switches_truth(granite_robot):
    release = replace(
        granite_robot.spec, attachments=granite_robot.spec.attachments[:1], payload=None
    )
    settings = SimulatorSettings(payload_changes=(PayloadChange(1.0, release),))
    sim = TruthSimulator(granite_robot, settings, seed=0)
    sim.reset(np.array([0, 0, 0, 0.01, 0, 0.05]))
    m0 = sim.parameters.mass_kg
    sim.step(np.zeros(3), 0.5)
    assert sim.parameters.mass_kg == m0 and not sim.events
    x_before = sim.state
    sim.step(np.zeros(3), 1.0)
    assert len(sim.events) == 1 and sim.events[0].time_s == pytest.approx(1.0)
    assert sim.parameters.mass_kg == pytest.approx(m0 - 11.8, abs=0.05)
    assert np.all(np.isfinite(sim.state)) and abs(sim.state[3] - x_before[3]) < 0.01


def test_bad_settings_are_one_line_errors(granite_robot):
    with pytest.raises(SettingsError, match="rate_hz must be >= 250"):
        SimulatorSettings(rate_hz=100)
    with pytest.raises(SettingsError, match="integer multiple"):
        SimulatorSettings(rate_hz=300)
    with pytest.raises(SettingsError, match="dropout_probability must be < 1"):
        SimulatorSettings(sensors=SensorSettings(dropout_probability=1.5))
    other = RobotSpec(mode="iss", attachments=(URDF_DIR / "cargo_bag.urdf",), payload=0)
    with pytest.raises(ScenarioError, match="mode"):
        TruthSimulator(granite_robot, SimulatorSettings(payload_changes=(PayloadChange(1, other),)))
    sim = TruthSimulator(granite_robot)
    with pytest.raises(ScenarioError, match="initial state"):
        sim.reset(np.zeros(4))


def test_granite_viscous_friction_decays_velocity(granite_robot):
    from rattle6d.sim import EnvironmentSettings

    c = 0.5  # N s/m
    settings = replace(
        IDEAL, sensors=NOISELESS, environment=EnvironmentSettings(viscous_friction_Nspm=c)
    )
    sim = TruthSimulator(granite_robot, settings, seed=0)
    # along y the friction force at CM0 acts through the CoM (offset along y): no torque
    sim.reset(np.array([0, 0, 0, 0, 0.05, 0]))
    sim.step(np.zeros(3), 10.0)
    m = granite_robot.parameters.mass_kg
    assert sim.state[4] == pytest.approx(0.05 * np.exp(-c / m * 10.0), rel=1e-3)


def test_iss_disturbance_has_the_stationary_std(iss_robot):
    from rattle6d.sim import EnvironmentSettings
    from rattle6d.sim.environment import Environment

    env = Environment(
        EnvironmentSettings(disturbance_force_std_N=0.01, disturbance_correlation_s=0.5),
        "iss",
        np.random.default_rng(0),
    )
    env.reset()
    samples = np.array([env.wrench(np.zeros(6), 0.004) for _ in range(50000)])
    assert np.std(samples[:, :3]) == pytest.approx(0.01, rel=0.1)
    np.testing.assert_array_equal(samples[:, 3:], 0.0)
    lag = int(0.5 / 0.004)
    corr = np.corrcoef(samples[:-lag, 0], samples[lag:, 0])[0, 1]
    assert corr == pytest.approx(np.exp(-1), abs=0.1)
