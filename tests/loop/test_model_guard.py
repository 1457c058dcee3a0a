"""The loop hands only plausible estimates to the planners and the controller."""

from dataclasses import replace
from pathlib import Path

import numpy as np

import rattle6d
from rattle6d.loop.components import build_components
from rattle6d.loop.model_guard import ModelGuard, plausible
from rattle6d.loop.rattle import RattleLoop
from rattle6d.model.parameters import InertialParameters

SHORT = Path(__file__).resolve().parents[2] / "scenarios" / "granite_short.toml"


def scaled(estimate, factor: float, std_factor: float = 1.0):
    """The estimate with its mass (named value, body) and the mass std scaled."""
    named, std = estimate.named.copy(), estimate.named_std.copy()
    named[0] *= factor
    std[0] *= factor * std_factor
    p = estimate.parameters
    body = InertialParameters(p.mass_kg * factor, p.com_body_m, p.inertia_com_kgm2)
    return replace(estimate, named=named, named_std=std, parameters=body)


def test_plausible_refuses_absurd_masses_uncertain_masses_and_non_finite_values():
    sc = rattle6d.load_scenario(SHORT)
    ekf = build_components(sc, 0).estimator
    est, prior = ekf.estimate(), ekf.coordinates.reference
    assert plausible(est, prior, 10.0)
    assert plausible(scaled(est, 9.9), prior, 10.0)
    assert plausible(scaled(est, 1 / 9.9), prior, 10.0)
    assert not plausible(scaled(est, 10.1), prior, 10.0)
    assert not plausible(scaled(est, 1 / 10.1), prior, 10.0)
    assert not plausible(scaled(est, 1e5), prior, 10.0)
    # a one-sigma interval reaching zero mass: nothing is known
    ratio = est.parameters.mass_kg / est.named_std[0]
    assert not plausible(scaled(est, 1.0, ratio * 1.01), prior, 10.0)
    assert plausible(scaled(est, 1e5), prior, None)  # the range switched off
    bad = est.named.copy()
    bad[1] = np.nan
    assert not plausible(replace(est, named=bad), prior, None)
    guard = ModelGuard(est, prior, 10.0)
    assert guard(scaled(est, 2.0)).parameters.mass_kg == 2.0 * est.parameters.mass_kg
    kept = guard.last
    assert guard(scaled(est, 1e5)) is kept and guard.refused == 1


def test_a_diverging_estimate_never_reaches_the_controller_and_is_counted():
    """The filter reports a 1e5 times heavier body after 4 s: the loop keeps the last sane one."""
    sc = rattle6d.load_scenario(SHORT, ["run.model_update_period_s=2.0"])
    c = build_components(sc, 3)
    ekf, controller = c.estimator, c.controller
    true_estimate, true_step, masses = ekf.estimate, controller.step, []

    def diverged():
        est = true_estimate()
        return scaled(est, 1e5) if ekf.time_s >= 4.0 else est

    def step(x, x_ref, u_ref, theta):
        masses.append(float(theta[0]))
        return true_step(x, x_ref, u_ref, theta)

    ekf.estimate, controller.step = diverged, step
    out = RattleLoop(c, 3).run(0.0)
    prior_mass = ekf.coordinates.reference.mass_kg
    assert out.status == "reached"
    assert out.counters.implausible_estimates > 0
    assert max(masses) <= 10 * prior_mass
    # before the divergence the loop did push new estimates (the guard is not stuck)
    assert len(set(masses)) > 1
