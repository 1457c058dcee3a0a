from pathlib import Path

import numpy as np

from rattle6d.estimation.adapters import ekf_settings_from_scenario, prior_from_scenario
from rattle6d.estimation.ekf import ParameterEkf
from rattle6d.model.robot import load_robot
from rattle6d.scenario.loader import load_scenario
from rattle6d.sim import TruthSimulator
from rattle6d.sim.adapters import simulator_settings_from_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def test_shipped_scenarios_build_simulator_and_filter():
    for name in ("granite_payload.toml", "iss_jpm_cargo.toml"):
        sc = load_scenario(SCENARIOS / name)
        robot = load_robot(sc.robot)
        sim_settings = simulator_settings_from_scenario(sc.simulator, sc.limits, sc.robot)
        prior = prior_from_scenario(sc.estimator, robot.parameters)
        assert prior.mass_kg == sc.estimator.initial_guess["m"]
        settings = ekf_settings_from_scenario(sc.estimator, sim_settings, robot.mode)
        ekf = ParameterEkf(robot.mode, prior, settings)
        assert ekf.names == tuple(
            n for n in ekf.coordinates.named_names if n in sc.estimator.parameters
        )
        sim = TruthSimulator(robot, sim_settings, seed=0)
        sim.reset(sim.state)
        ms = sim.step(np.zeros(ekf.nv), 0.1)
        for m in ms:
            ekf.step(np.zeros(ekf.nv), 0.016, m.twist_body if m.valid else None)
        assert np.all(np.isfinite(ekf.P))


def test_matched_settings_carry_the_simulator_noise_and_limits():
    from rattle6d.estimation.adapters import matched_to_simulator
    from rattle6d.estimation.settings import EkfSettings
    from rattle6d.sim import SimulatorSettings

    sim = SimulatorSettings()
    s = matched_to_simulator(sim, EkfSettings(estimated=("m",)), mode="granite")
    assert s.estimated == ("m",)
    assert s.wrench_limit == (0.85, 0.41, 0.041)
    assert s.actuator_time_constant_s == sim.actuators.time_constant_s
    assert s.wrench_noise_correlation_s == 1 / sim.rate_hz
    assert matched_to_simulator(sim).wrench_limit is None  # no mode: layout unknown
