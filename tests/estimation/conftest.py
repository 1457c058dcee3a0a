"""Helpers: run the EKF on truth-simulator data under a multisine excitation."""

from __future__ import annotations

import numpy as np
import pytest

from rattle6d.estimation.ekf import ParameterEkf
from rattle6d.estimation.settings import EkfSettings
from rattle6d.loop.components import filter_noise
from rattle6d.model.limits import Limits
from rattle6d.sim import SimulatorSettings, TruthSimulator
from rattle6d.sim.excitation import Multisine

CONTROL_S = 0.096
AMPLITUDE = {"granite": (0.3, 0.3, 0.03), "iss": (0.3, 0.3, 0.3, 0.03, 0.03, 0.03)}


def run_ekf(
    robot, sim_settings, prior, duration_s, seed=0, base=None, ekf=None, corrupt=None, log=False
):
    """Simulate ``duration_s`` of multisine excitation and filter it.

    ``corrupt(k, twist) -> twist`` may alter the k-th measurement.
    Returns (ekf, sim, log dict).
    """
    mode = robot.mode.name
    if ekf is None:
        noise = filter_noise(sim_settings, Limits(), robot.mode)
        ekf = ParameterEkf(mode, prior, base or EkfSettings(), noise)
    sim = TruthSimulator(robot, sim_settings, seed=seed)
    sim.reset(sim.state, time_s=ekf.time_s)  # a filter handed over keeps its clock
    exc = Multisine(AMPLITUDE[mode], seed=seed)
    ekf.update(sim.measure().twist_body)
    k = 0
    out = {"t": [], "twist": [], "u": [], "dt": [], "status": []}
    # Control period = 6 sensor periods, so commands change on sample times.
    for _ in range(round(duration_s / CONTROL_S)):
        u = exc(sim.time_s)
        for m in sim.step(u, CONTROL_S):
            dt = m.time_s - ekf.time_s
            ekf.predict(u, dt)
            twist = m.twist_body if m.valid else None
            if corrupt is not None and twist is not None:
                twist = corrupt(k, twist.copy())
            rep = ekf.update(twist)
            if log:
                out["t"].append(m.time_s)
                out["twist"].append(sim.state[m.twist_slice])
                out["u"].append(u)
                out["dt"].append(dt)
                out["status"].append(rep.status)
            k += 1
        ekf.predict_to(sim.time_s, u)
    return ekf, sim, {key: np.array(v) for key, v in out.items()}


def default_noise(mode: str):
    """The noise model of the default simulator (and limits) for ``mode``."""
    return filter_noise(SimulatorSettings(), Limits(), mode)


@pytest.fixture(scope="session")
def ekf_runner():
    """The :func:`run_ekf` helper."""
    return run_ekf
