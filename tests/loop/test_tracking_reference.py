"""The NMPC's reference window sampled from a local plan, and past its end."""

from __future__ import annotations

import numpy as np
import pytest

from rattle6d.dynamics import FreeFlyerDynamics
from rattle6d.dynamics.state import velocity_world
from rattle6d.loop.reference import tracking_reference

PLAN_DT, CTRL_DT, N = 0.3, 0.1, 20
THETA = {  # named parameters: m, c, inertia (granite: m, cx, cy, Izz)
    "iss": np.array([9.6, 0.0, 0.0, 0.0, 0.15, 0.15, 0.15, 0.0, 0.0, 0.0]),
    "granite": np.array([18.9, 0.0, 0.0, 0.25]),
}


def _plan(mode: str):
    """A plan at constant world velocity under zero input (free flight), 10 stages."""
    dyn = FreeFlyerDynamics(mode, "named")
    theta = THETA[mode]
    x = np.zeros(dyn.nx)
    if mode == "iss":
        x[3:7] = [0.0, 0.0, np.sin(0.3), np.cos(0.3)]  # yawed: body and world axes differ
        x[7:10] = [0.05, -0.02, 0.01]
    else:
        x[2], x[3:5] = 0.6, [0.05, -0.02]
    states, u = [x], np.zeros(dyn.nu)
    for _ in range(10):
        states.append(dyn.step_numeric(states[-1], u, theta, PLAN_DT))
    return dyn, np.array(states), np.zeros((10, dyn.nu))


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_inside_the_plan_the_reference_interpolates_its_states(mode):
    dyn, states, inputs = _plan(mode)
    x_ref, u_ref = tracking_reference(dyn, states, inputs, PLAN_DT, 0.6, N, CTRL_DT, 2.0)
    np.testing.assert_allclose(x_ref[0], states[2], atol=1e-12)
    np.testing.assert_allclose(x_ref[3], states[3], atol=1e-12)
    np.testing.assert_array_equal(u_ref, 0.0)


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_past_the_end_the_reference_coasts_then_rests(mode):
    dyn, states, inputs = _plan(mode)
    m = dyn.mode
    end_t = 10 * PLAN_DT
    t_now = end_t - 0.5  # the controller's window reaches 1.5 s past the end
    x_ref, _ = tracking_reference(dyn, states, inputs, PLAN_DT, t_now, N, CTRL_DT, 1.0)
    times = t_now + CTRL_DT * np.arange(N + 1)
    v_end = velocity_world(m, states[-1])
    for t, x in zip(times, x_ref, strict=True):
        if t < end_t:
            continue
        tau = min(t - end_t, 1.0)
        np.testing.assert_allclose(x[m.position], states[-1][m.position] + tau * v_end, atol=1e-12)
        if t - end_t < 1.0 - 1e-9:  # coasting: the plan's own free flight, continued
            np.testing.assert_allclose(x[m.velocity], states[-1][m.velocity], atol=1e-12)
        else:
            np.testing.assert_array_equal(x[m.twist], 0.0)
    # coasting is what the dynamics do with zero input: one more plan stage agrees
    x_next = dyn.step_numeric(states[-1], np.zeros(dyn.nu), THETA[mode], PLAN_DT)
    k = int(np.argmin(np.abs(times - (end_t + PLAN_DT))))
    np.testing.assert_allclose(x_ref[k][m.position], x_next[m.position], atol=1e-9)


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_without_a_coast_the_reference_rests_at_the_plans_end(mode):
    dyn, states, inputs = _plan(mode)
    x_ref, _ = tracking_reference(dyn, states, inputs, PLAN_DT, 10 * PLAN_DT - 0.5, N, CTRL_DT)
    rest = states[-1].copy()
    rest[dyn.mode.twist] = 0.0
    np.testing.assert_allclose(x_ref[-1], rest, atol=1e-12)
    np.testing.assert_allclose(x_ref[6:], np.tile(rest, (N - 5, 1)), atol=1e-12)
