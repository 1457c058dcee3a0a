"""RTI fixed point vs the ipopt-converged baseline, and warm-started agreement in a loop."""

from __future__ import annotations

import numpy as np
import pytest
from nmpc_helpers import LIMITS, SHORT, AbaPlant, biased, rest_to_rest_reference, theta_of, window

from rattle6d.control import ControlStatus, RtiController
from rattle6d.control.converged import IpoptController


def _problem(dyn, seed):
    rng = np.random.default_rng(seed)
    if dyn.mode.name == "iss":
        theta = np.array([15.27, 0.01, -0.02, 0.0, 0.3, 0.3, 0.3, 0, 0, 0])
        x0 = dyn.integrate(
            np.r_[0.1, 0, 0, 0, 0, 0, 1, np.zeros(6)],
            np.r_[0, 0, 0, 0.2, 0.4, 0, 0.01, 0.02, 0, 0.05, 0.01, 0.02],
        )
    else:
        theta = np.array([31.0, 0.01, -0.1, 1.0])
        x0 = np.r_[0.1, 0.2, 0.3, 0.01, 0.02, 0.05]
    n = SHORT.horizon_steps
    scale = 0.03 if dyn.mode.name == "iss" else 0.005
    x_ref = np.array([dyn.integrate(x0, scale * rng.normal(size=dyn.ndx)) for _ in range(n + 1)])
    u_ref = 0.01 * rng.normal(size=(n, dyn.nu))
    return theta, x0, x_ref, u_ref


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_rti_fixed_point_equals_ipopt_solution(mode, dynamics, tracking_models):
    dyn = dynamics[mode]
    rti = RtiController(dyn, SHORT, LIMITS, tracking_models[mode])
    # The moment rows are inequalities: at ipopt's default 1e-8 its barrier leaves a
    # box bound the solution touches ~1e-5 inside.
    ipopt = IpoptController(dyn, SHORT, LIMITS, tracking_models[mode], tol=1e-10)
    theta, x0, x_ref, u_ref = _problem(dyn, seed=4)
    u_rti, iterations = rti.solve_converged(x0, x_ref, u_ref, theta)
    step = ipopt.step(x0, x_ref, u_ref, theta)
    assert step.status is ControlStatus.SOLVED and step.fallback is None
    assert iterations < 50
    active = np.isclose(np.abs(u_rti), rti.u_max, rtol=0, atol=1e-9)
    assert active.any() and not active.all()  # the box matters on this problem
    np.testing.assert_allclose(u_rti, step.u_sequence, atol=1e-5 * rti.u_max.max())
    # ipopt's states are the rollout of its inputs (gaps closed).
    x = x0
    for k in range(SHORT.horizon_steps):
        x = dyn.step_numeric(x, step.u_sequence[k], theta, SHORT.dt_s)
        np.testing.assert_allclose(dyn.difference(step.x_predicted[k + 1], x), 0, atol=1e-7)


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_rti_and_ipopt_track_alike_in_closed_loop(mode, dynamics, tracking_models, request):
    robot = request.getfixturevalue(f"{mode}_robot")
    dyn = dynamics[mode]
    theta = theta_of(mode, biased(robot.parameters))
    controllers = [
        RtiController(dyn, SHORT, LIMITS, tracking_models[mode]),
        IpoptController(dyn, SHORT, LIMITS, tracking_models[mode]),
    ]
    x_start = dyn.integrate(
        np.r_[0, 0, 0, 0, 0, 0, 1, np.zeros(6)] if mode == "iss" else np.zeros(6),
        np.full(dyn.ndx, 0.0),
    )
    peak = (
        np.r_[0.1, -0.05, 0.05, 0.005, 0.008, -0.01] if mode == "iss" else np.r_[0.1, -0.05, 0.01]
    )
    x_ref, u_ref = rest_to_rest_reference(dyn, theta, x_start, peak, SHORT.dt_s, 30, 40)
    plant = AbaPlant(mode, robot.parameters)
    offset = np.zeros(dyn.ndx)
    offset[0] = 0.03
    states = [dyn.integrate(x_start, offset)] * 2
    inputs = [[], []]
    for k in range(30):
        xw, uw = window(x_ref, u_ref, k, SHORT.horizon_steps)
        for i, ctl in enumerate(controllers):
            step = ctl.step(states[i], xw, uw, theta)
            assert step.ok, step.status
            inputs[i].append(step.u_body)
            states[i] = plant.step(states[i], step.u_body, SHORT.dt_s)
    u_rti, u_ipopt = np.array(inputs[0]), np.array(inputs[1])
    assert np.abs(u_rti - u_ipopt).max() < 0.01 * controllers[0].u_max.max()
    assert np.abs(u_rti - u_ipopt)[10:].max() < 3e-3 * controllers[0].u_max.max()
    np.testing.assert_allclose(dyn.difference(states[0], states[1]), 0, atol=1e-4)
