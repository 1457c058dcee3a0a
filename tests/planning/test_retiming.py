"""The global plan retimed from the robot's speed (the loop's fallback segment)."""

from __future__ import annotations

import numpy as np
import pytest

from rattle6d.planning.global_plan import GlobalPlan, PlanStatus, propagate
from rattle6d.planning.retiming import progress_rate_start, retimed_segment

MASS_KG, ACCEL = 10.0, 0.01
DT, STEPS, RAMP, V_MAX = 0.1, 300, 0.005, 0.2


def _line_plan() -> GlobalPlan:
    """Along x and y: 10 s of acceleration, 20 s of cruise at 0.1 m/s, 10 s of braking."""
    direction = np.array([0.8, 0.6, 0.0])
    forces = [MASS_KG * ACCEL * direction, np.zeros(3), -MASS_KG * ACCEL * direction]
    durations = np.array([10.0, 20.0, 10.0])
    states = [np.zeros(6)]
    for f, d in zip(forces, durations, strict=True):
        states.append(propagate(states[-1], f, MASS_KG, d))
    return GlobalPlan(
        PlanStatus.SOLVED,
        "solved",
        "rrt",
        1,
        0.0,
        MASS_KG,
        MASS_KG * ACCEL,
        states=np.array(states),
        controls_N=np.array(forces),
        durations_s=durations,
    )


def test_at_the_plans_speed_the_segment_is_the_plan():
    plan = _line_plan()
    v_plan = plan.state_at(15.0)[3:]
    pv = retimed_segment(plan, 15.0, v_plan, STEPS, DT, RAMP, V_MAX)
    expected = np.array([plan.state_at(15.0 + DT * k) for k in range(STEPS + 1)])
    np.testing.assert_allclose(pv, expected, atol=1e-12)


def test_from_rest_the_reference_starts_at_rest_on_the_plans_path():
    plan = _line_plan()
    pv = retimed_segment(plan, 15.0, np.zeros(3), STEPS, DT, RAMP, V_MAX)
    p, v = pv[:, :3], pv[:, 3:]
    np.testing.assert_allclose(pv[0], np.r_[plan.state_at(15.0)[:3], 0, 0, 0], atol=1e-12)
    # On the path: every position is a plan position at a later, monotone plan time.
    times = np.linspace(0.0, plan.duration_s, 40001)
    path = np.array([plan.state_at(t)[:3] for t in times])
    nearest = np.array([np.argmin(np.linalg.norm(path - q, axis=1)) for q in p])
    assert np.all(np.diff(nearest) >= 0)
    assert np.max(np.min(np.linalg.norm(path[None] - p[:, None], axis=2), axis=1)) < 1e-4
    # The velocity is that of the positions (central differences), except where the
    # acceleration jumps (the ramp's end at 20 s, the plan's braking at 30 s of plan
    # time): there a central difference is off by up to half a step of that jump.
    error = np.linalg.norm(v[1:-1] - (p[2:] - p[:-2]) / (2 * DT), axis=1)
    assert np.count_nonzero(error > 1e-5) <= 2
    assert error.max() <= 0.5 * DT * (ACCEL + RAMP)
    # ... and the acceleration exceeds the plan's own (<= ACCEL) by at most the ramp's.
    accel = np.linalg.norm(np.diff(v, axis=0) / DT, axis=1)
    assert accel.max() <= ACCEL + RAMP + 1e-9
    assert accel[:10].max() == pytest.approx(RAMP, rel=1e-6)  # the ramp alone, at 0.1 m/s
    assert np.linalg.norm(v[150]) < 0.1 - 1e-3  # still ramping at 15 s: slower than the plan


def test_a_slow_plan_is_caught_up_at_its_own_speed():
    """The ramp is scaled by the plan's top speed (0.1 m/s), not the bound (0.2 m/s).

    From rest the rate reaches 1 after 0.1 / RAMP = 20 s (10 s of plan time in):
    from then on the segment is the plan on its own clock. Scaled by the bound it
    would still lag at 30 s.
    """
    plan = _line_plan()
    pv = retimed_segment(plan, 12.0, np.zeros(3), 300, DT, RAMP, V_MAX)
    for k in range(200, 301, 10):
        np.testing.assert_allclose(pv[k], plan.state_at(12.0 + 10.0 + (DT * k - 20.0)), atol=1e-12)
    # The acceleration bound holds with the plan's own top speed (finite differences).
    accel = np.linalg.norm(np.diff(pv[:, 3:], axis=0) / DT, axis=1)
    assert accel.max() <= ACCEL + RAMP + 1e-9


def test_after_the_ramp_the_plan_runs_at_its_own_clock():
    """Ramp 0.02 m/s^2 over the top speed 0.1 m/s: the rate reaches 1 after 5 s, 2.5 s in."""
    plan = _line_plan()
    pv = retimed_segment(plan, 12.0, np.zeros(3), 200, DT, 0.02, V_MAX)
    for k in range(50, 201, 10):
        np.testing.assert_allclose(pv[k], plan.state_at(12.0 + 2.5 + (DT * k - 5.0)), atol=1e-12)


@pytest.mark.parametrize(
    ("velocity", "rate"),
    [((0.0, 0.0, 0.0), 0.0), ((0.04, 0.03, 0.0), 0.5), ((-0.08, -0.06, 0), 0.0), ((1, 1, 0), 1.0)],
)
def test_the_start_rate_is_the_speed_along_the_plan(velocity, rate):
    plan = _line_plan()  # 0.1 m/s along (0.8, 0.6, 0) at 15 s
    assert progress_rate_start(plan, 15.0, np.asarray(velocity, float)) == pytest.approx(rate)


def test_a_plan_at_rest_keeps_its_own_timing():
    plan = _line_plan()
    assert progress_rate_start(plan, 0.0, np.zeros(3)) == 1.0
    pv = retimed_segment(plan, plan.duration_s, np.zeros(3), 10, DT, RAMP, V_MAX)
    np.testing.assert_allclose(pv, np.tile(plan.states[-1], (11, 1)), atol=1e-12)
