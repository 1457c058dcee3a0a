"""The EKF is consistent on the full ISS plant, and recovers from a wrong prior in the loop.

The plant is the shipped scenario's (flexible arm servo holding the 5 kg bag,
actuator lag and noise white per simulator step); the filter is built by the
component factory. NEES: the prior is the scenario's (20 % off in mass,
products of inertia zero, 1-2 prior sigma off); after 10 s of excitation the
data dominate it, so the final NEES is chi-square with the number of parameters
as degrees of freedom and its mean over the seeds must lie in the 95 % band.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import chi2

from rattle6d.estimation.ekf import ParameterEkf
from rattle6d.loop.components import arm_modes, build_simulator, filter_noise
from rattle6d.loop.rattle import run_loop
from rattle6d.model.robot import load_robot
from rattle6d.scenario import load_scenario
from rattle6d.sim.excitation import Multisine

CONTROL_S = 0.096  # six sensor periods: commands change on sample times
AMPLITUDE = {"granite": (0.3, 0.3, 0.03), "iss": (0.4, 0.3, 0.3, 0.04, 0.03, 0.03)}


def run(sc, robot, ekf, duration_s, seed):
    """Multisine excitation (held per control period) of the scenario's plant, filtered."""
    sim = build_simulator(sc, robot, seed)
    exc = Multisine(AMPLITUDE[sc.mode.name], base_frequency_hz=0.1, seed=seed)
    statuses = [ekf.update(sim.measure().twist_body).status]
    for _ in range(round(duration_s / CONTROL_S)):
        u = exc(sim.time_s)
        for m in sim.step(u, CONTROL_S):
            ekf.predict_to(m.time_s, u)
            statuses.append(ekf.update(m.twist_body).status)
        ekf.predict_to(sim.time_s, u)
    return np.array(statuses)


def nees_over_seeds(sc, robot, seeds, duration_s, arm=True):
    """Final NEES per seed and the share of gated measurements (the scenario's prior)."""
    truth = robot.parameters
    noise = filter_noise(sc.simulator, sc.limits, sc.mode)
    prior = sc.estimator.initial_body(robot.robot_parameters)
    nees, rejected, measured = [], 0, 0
    for seed in seeds:
        modes = arm_modes(sc.simulator, robot, noise) if arm else None
        ekf = ParameterEkf(sc.mode, prior, sc.estimator, noise, arm=modes)
        statuses = run(sc, robot, ekf, duration_s, seed)
        nees.append(ekf.nees(truth))
        rejected += int(np.isin(statuses, ["rejected", "resynchronised"]).sum())
        measured += len(statuses)
        assert ekf.counters.repaired_covariance == 0
    return np.array(nees), rejected / measured


def band(n: int, p: int) -> tuple[float, float]:
    """95 % band of the mean of n chi-square(p) variables."""
    return chi2.ppf(0.025, n * p) / n, chi2.ppf(0.975, n * p) / n


def test_iss_cargo_nees_in_its_band_and_under_one_percent_gated():
    sc = load_scenario("iss_jpm_cargo")
    robot = load_robot(sc.robot)
    nees, rejected = nees_over_seeds(sc, robot, range(6), 10.0)
    lo, hi = band(len(nees), 10)
    assert lo <= nees.mean() <= hi, (nees, lo, hi)
    assert rejected < 0.01
    # the rigid-body filter on the same plant is over-confident (the arm's flex twist)
    rigid, _ = nees_over_seeds(sc, robot, range(2), 10.0, arm=False)
    assert rigid.mean() > 2 * hi, rigid


def closed_loop_mass_z(overrides, seed=0):
    """The loop on granite_payload with a mass guess five times too high: |z| of m.

    Returns:
        The outcome and |z| of the mass at every control step.
    """
    sc = load_scenario("granite_payload", ["estimator.initial_guess.m=156.84", *overrides])
    out = run_loop(sc, seed=seed)
    tr = out.trace
    m, std = np.array(tr.theta_est)[:, 0], np.array(tr.theta_std)[:, 0]
    return out, np.abs(m - np.array(tr.theta_true)[:, 0]) / std


@pytest.mark.parametrize("seed", [0, 1])
def test_mass_guess_five_times_off_is_recovered_within_three_sigma_before_the_goal(seed):
    """Seed 1 ran into the table's edge at 10.5 s while the 157 kg model was in use."""
    # prior std 4.47 kg: the truth (31.4 kg) is 28 prior sigma from the 157 kg guess
    out, z = closed_loop_mass_z([], seed)
    t = np.array(out.trace.t_s)
    assert out.status == "reached"
    assert out.estimate.counters.consistency_reinflations >= 1
    assert np.all(z[t >= 5.0] <= 3.0)  # from 5 s on, to the goal
    assert abs(out.estimate.parameters.mass_kg / out.truth.parameters.mass_kg - 1) < 0.02
    # the rejected model was replaced within seconds, well before the 16 s period,
    # and the global plan made for 157 kg replanned
    early = [t for t, what in out.counters.events if what.startswith("model handed over early")]
    assert out.counters.early_model_updates == len(early) == 1
    assert early[0] < 8.0
    assert out.counters.global_replans >= 1
    assert out.global_plan.mass_kg < 40.0
    if seed != 0:
        return
    # without the consistency test the filter stays confidently wrong for much longer
    off, z_off = closed_loop_mass_z(['estimator.consistency_window_s="none"'])
    assert off.estimate.counters.consistency_reinflations == 0
    t_off = np.array(off.trace.t_s)
    assert np.all(z_off[(t_off >= 5.0) & (t_off <= 10.0)] > 10.0)
