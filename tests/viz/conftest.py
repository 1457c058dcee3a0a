"""Fixtures of the viz tests: a granite and an ISS scenario with a synthetic run each."""

from __future__ import annotations

import pytest
from viz_cases import granite_scenario, iss_scenario, make_log

from rattle6d.model.robot import load_robot


@pytest.fixture(scope="session")
def granite_case():
    scenario = granite_scenario()
    robot = load_robot(scenario.robot)
    return scenario, robot, make_log(scenario, robot, swap_at_s=40.0)


@pytest.fixture(scope="session")
def iss_case():
    scenario = iss_scenario()
    robot = load_robot(scenario.robot)
    return scenario, robot, make_log(scenario, robot, seed=1, info_aware=False)
