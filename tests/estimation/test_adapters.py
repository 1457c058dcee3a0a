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
        assert ekf.names == tuple(n for n in ekf.coordinates.named_names
                                  if n in sc.estimator.parameters)
        sim = TruthSimulator(robot, sim_settings, seed=0)
        sim.reset(sim.state)
        ms = sim.step(np.zeros(ekf.nv), 0.1)
        for m in ms:
            ekf.step(np.zeros(ekf.nv), 0.016, m.twist_body if m.valid else None)
        assert np.all(np.isfinite(ekf.P))
