"""Closed loop on the truth simulator (rattle6d.sim) with a 20 % parameter error.

The simulator is the truth multibody plant with its default settings: the
arm held by a 20 Hz joint servo, a 50 ms actuator lag, localization noise
(1 mm, 2 mrad, 1 mm/s, 1 mrad/s). The controller gets the measured state and an
estimate with mass -20 %, CoM offset x0.8 and inertia +20 %, and tracks a
rest-to-rest reference rolled out on that estimate (N = 20, dt = 0.1 s).
"""

from __future__ import annotations

import numpy as np
import pytest
from nmpc_helpers import (
    LIMITS,
    SHORT,
    STIFF,
    biased,
    rest_state,
    rest_to_rest_reference,
    theta_of,
    window,
)

from rattle6d.control import NmpcSettings, RtiController
from rattle6d.sim import TruthSimulator

SETTINGS = NmpcSettings(time_budget_s=10.0, weights=STIFF)  # no wall-time dependence in tests
PEAK = {"iss": np.r_[0.12, -0.08, 0.05, 0.008, 0.01, -0.012], "granite": np.r_[0.12, -0.08, 0.01]}
#: Stated bounds, after a 4 s transient from a 3 cm / 0.1 rad initial offset.
BOUNDS = {"iss": (0.005, 0.008), "granite": (0.02, 0.012)}  # (position m, attitude rad)


def run_closed_loop(mode, robot, dyn, model, steps, theta_schedule, seed=7):
    """Run RTI on the truth simulator; return errors, commands and the controller."""
    ctl = RtiController(dyn, SETTINGS, LIMITS, model)
    theta0 = theta_schedule(0)
    n = SETTINGS.horizon_steps
    x_ref, u_ref = rest_to_rest_reference(
        dyn, theta0, rest_state(mode), PEAK[mode], SETTINGS.dt_s, 80, steps + n
    )
    sim = TruthSimulator(robot, seed=seed)
    offset = np.zeros(dyn.ndx)
    offset[0], offset[dyn.mode.position.stop] = 0.03, 0.1  # x and first attitude axis
    sim.reset(dyn.integrate(x_ref[0], offset))
    measured = sim.measure().state
    errors, commands, steps_out = [], [], []
    for k in range(steps):
        xw, uw = window(x_ref, u_ref, k, n)
        step = ctl.step(measured, xw, uw, theta_schedule(k))
        steps_out.append(step)
        commands.append(step.u_body)
        measured = sim.step(step.u_body, SETTINGS.dt_s)[-1].state
        errors.append(np.asarray(model.residual(sim.state, x_ref[k + 1])[0]).ravel())
    return np.array(errors), np.array(commands), steps_out, ctl


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_tracks_reference_with_20_percent_parameter_error(mode, dynamics, tracking_models, request):
    robot = request.getfixturevalue(f"{mode}_robot")
    dyn = dynamics[mode]
    theta = theta_of(mode, biased(robot.parameters))
    errors, commands, steps, ctl = run_closed_loop(
        mode, robot, dyn, tracking_models[mode], 110, lambda k: theta
    )
    assert all(s.ok for s in steps), ctl.stats.by_status
    assert np.all(np.abs(commands) <= ctl.u_max + 1e-12)  # input limits
    assert np.any(np.abs(commands) > 0.99 * ctl.u_max)  # ... and they were reached
    lay = dyn.mode
    n_pos = lay.position.stop
    n_att = 3 if mode == "iss" else 1
    pos = np.linalg.norm(errors[:, :n_pos], axis=1)
    att = np.linalg.norm(errors[:, n_pos : n_pos + n_att], axis=1)
    pos_bound, att_bound = BOUNDS[mode]
    assert pos[40:].max() < pos_bound and att[40:].max() < att_bound
    assert pos[-10:].max() < pos_bound / 2 and att[-10:].max() < att_bound / 2
    assert pos.max() < 0.03 + 0.02  # no overshoot beyond the initial offset


def test_parameter_update_mid_run_without_rebuild(granite_robot, dynamics, tracking_models):
    mode, dyn = "granite", dynamics["granite"]
    wrong = theta_of(mode, biased(granite_robot.parameters))
    right = theta_of(mode, granite_robot.parameters)
    switch = 30

    def schedule(k):
        return wrong if k < switch else right

    errors_upd, _, steps_upd, ctl = run_closed_loop(
        mode, granite_robot, dyn, tracking_models[mode], 80, schedule
    )
    built = (ctl.linearise, ctl.qp, ctl.model.stage, ctl.model.residual, ctl._buffer)
    errors_fix, _, steps_fix, _ = run_closed_loop(
        mode, granite_robot, dyn, tracking_models[mode], 80, lambda k: wrong
    )
    assert all(s.ok for s in steps_upd)
    # Same built objects after the update (identity, not equality) ...
    assert built == (ctl.linearise, ctl.qp, ctl.model.stage, ctl.model.residual, ctl._buffer)
    # ... and the new parameters are the ones predicting: first predicted state after the
    # switch is the rollout of the warm start with the TRUE parameters.
    step = steps_upd[switch]
    x_meas = step.x_predicted[0]
    u_guess0 = steps_upd[switch - 1].u_sequence[1]
    np.testing.assert_allclose(
        step.x_predicted[1], dyn.step_numeric(x_meas, u_guess0, right, SETTINGS.dt_s), atol=1e-12
    )
    wrong_pred = dyn.step_numeric(x_meas, u_guess0, wrong, SETTINGS.dt_s)
    assert np.abs(step.x_predicted[1] - wrong_pred).max() > 1e-6
    # Behaviour changes: the commands differ from those of the run that kept the wrong
    # estimate (the reference is the same), and tracking stays within the bounds.
    u_upd = np.array([s.u_body for s in steps_upd[switch:]])
    u_fix = np.array([s.u_body for s in steps_fix[switch:]])
    assert np.abs(u_upd - u_fix).max() > 0.01 * ctl.u_max.max()
    assert np.linalg.norm(errors_upd[switch + 10 :, :2], axis=1).max() < BOUNDS[mode][0]
    # Up to the switch both runs are the same (to rounding: threaded BLAS sums in any order).
    np.testing.assert_allclose(errors_upd[:switch], errors_fix[:switch], rtol=0, atol=1e-9)


@pytest.mark.parametrize("speed_limit", [True, False])
def test_a_reference_faster_than_the_limit_is_flown_at_the_limit(
    speed_limit, dynamics, tracking_models
):
    """A reference running away at twice the speed limit: with the limit in the QP the
    plant's speed stays at the limit (the wrench alone would let it exceed it)."""
    import dataclasses

    dyn = dynamics["iss"]
    theta = np.array([15.27, 0.0, 0.0, 0.0, 0.3, 0.35, 0.28, 0.0, 0.0, 0.0])
    limits = dataclasses.replace(LIMITS, velocity_mps=0.05)
    settings = dataclasses.replace(SHORT, speed_limit=speed_limit)
    ctl = RtiController(dyn, settings, limits, tracking_models["iss"])
    x = np.r_[0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0.0]
    n, dt = settings.horizon_steps, settings.dt_s
    peak = 0.0
    for step in range(150):
        t = step * dt + dt * np.arange(n + 1)
        x_ref = np.zeros((n + 1, dyn.nx))
        x_ref[:, 0] = 2 * limits.velocity_mps * t  # 0.1 m/s along x
        x_ref[:, 6] = 1.0
        x_ref[:, 7] = 2 * limits.velocity_mps
        out = ctl.step(x, x_ref, np.zeros((n, dyn.nu)), theta)
        x = dyn.step_numeric(x, out.u_body, theta, dt)
        peak = max(peak, float(np.linalg.norm(x[dyn.mode.velocity])))
    if speed_limit:
        assert peak <= 1.01 * limits.velocity_mps
        assert peak >= 0.98 * limits.velocity_mps  # it does run at the limit
    else:
        assert peak > 1.5 * limits.velocity_mps
