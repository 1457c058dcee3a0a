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
    return replace(estimate, named=named, named_std=std, body_of=lambda _eta: body)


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


def inflated(estimate, inertia_kgm2: float):
    """The estimate with ``inertia_kgm2`` about the body x and z axes (a real, huge body)."""
    p = estimate.parameters
    inertia = np.array(p.inertia_com_kgm2, dtype=float)
    inertia[0, 0] = inertia[2, 2] = inertia_kgm2
    inertia[1, 1] = max(inertia[1, 1], 1.5 * inertia_kgm2)  # keeps the triangle inequality
    body = InertialParameters(p.mass_kg, p.com_body_m, inertia)
    named = estimate.named.copy()
    names = list(estimate.names) if hasattr(estimate, "names") else None
    if names is None or len(named) == 10:
        named[4], named[5], named[6] = inertia[0, 0], inertia[1, 1], inertia[2, 2]
    return replace(estimate, named=named, body_of=lambda _eta: body)


ROUTE = Path(__file__).resolve().parents[2] / "tools" / "study" / "iss_route_jpm_us_lab.toml"


def test_a_body_too_large_for_the_robot_is_refused_though_its_mass_is_right():
    sc = rattle6d.load_scenario("iss_jpm_cargo")
    c = build_components(sc, 0)
    est, prior = c.estimator.estimate(), c.estimator.coordinates.reference
    guard = ModelGuard.of_run(c, 10.0)
    assert 0.3 < guard.ball_radius_m < 1.0  # Astrobee with the bag, from CM0
    huge = inflated(est, 150.0)  # 15 kg with 150 kg m^2: a radius of gyration of 3 m
    assert plausible(huge, prior, 10.0) is not plausible(huge, prior, 10.0, guard.ball_radius_m)
    assert plausible(est, prior, 10.0, guard.ball_radius_m)
    assert guard(huge) is guard.last and guard.refused == 1


def test_an_inertia_estimate_too_large_for_the_robot_never_reaches_the_controller():
    """JPM -> Node 2 -> US Lab, nominal, seed 0: the filter reports 150 kg m^2 about x and
    z from 4 s on (a diverged filter did, and the robot tracking that model turned 37 deg
    off its plan into the hatch). With the guard the controller never sees it."""
    seen = {}
    for factor in ("10", "none"):
        sc = rattle6d.load_scenario(
            ROUTE,
            [
                "run.time_limit_s=12.0",
                "run.model_update_period_s=2.0",
                f"estimator.plausible_mass_factor={factor}",
            ],
        )
        c = build_components(sc, 0)
        ekf, truth, step = c.estimator, c.estimator.estimate, c.controller.step
        ekf.estimate = lambda ekf=ekf, truth=truth: (
            inflated(truth(), 150.0) if ekf.time_s >= 4.0 else truth()
        )
        inertias = seen.setdefault(factor, [])

        def spy(x, x_ref, u_ref, theta, step=step, inertias=inertias):
            inertias.append(float(theta[4]))
            return step(x, x_ref, u_ref, theta)

        c.controller.step = spy
        out = RattleLoop(c, 0, nominal=True).run(0.0)
        assert out.status != "collision"
        if factor == "10":
            assert out.counters.implausible_estimates > 0
    assert max(seen["10"]) < 1.0 < 100.0 < max(seen["none"])
