"""The local plan's waypoint: on the global path, reachable from the robot's speed."""

from __future__ import annotations

import numpy as np
import pytest

import rattle6d
from rattle6d.dynamics.state import velocity_world
from rattle6d.loop.components import build_components, build_local_planner
from rattle6d.loop.local_step import LocalStep


@pytest.fixture(scope="module")
def lagging():
    """granite_short's plan and a robot at rest where the plan flies at its top speed."""
    scenario = rattle6d.load_scenario("granite_short")
    c = build_components(scenario, seed=0)
    mode, n = scenario.mode, scenario.mode.n_lin
    x0 = c.simulator.state
    gplan = c.global_planner.solve(
        x0[:n], velocity_world(mode, x0), scenario.goal, seed=scenario.global_planner.seed
    )
    assert gplan.solved
    step = LocalStep(
        scenario,
        c.global_planner,
        c.estimator,
        lambda gp: build_local_planner(scenario, c.robot, gp),
    )
    times = gplan.waypoint_times_s
    speeds = np.linalg.norm(gplan.waypoints[:, n:], axis=1)
    k = int(np.argmax(speeds))
    x_now = np.zeros(mode.nx)
    x_now[:n] = gplan.waypoints[k, :n]
    x_now[mode.n_lin] = np.arctan2(*np.array(scenario.start.attitude_quat_xyzw)[[2, 3]]) * 2
    return scenario, c, gplan, step, x_now, float(times[k]), float(speeds[k])


def test_the_waypoint_of_a_robot_at_rest_is_within_the_flight_modes_reach(lagging):
    scenario, c, gplan, step, x_now, _, speed_k = lagging
    n = scenario.mode.n_lin
    (states, _), prior, _ = step.planner_inputs(0.0, x_now, gplan, c.estimator.estimate())
    horizon_s = step.n * step.dt
    waypoint = states[-1]
    assert np.allclose(states[0][:n], x_now[:n])  # the segment starts at the robot
    # on the plan's path ...
    pts = np.array([gplan.state_at(t)[:n] for t in np.linspace(0.0, gplan.duration_s, 4000)])
    assert np.min(np.linalg.norm(pts - waypoint[:n], axis=1)) < 2e-3
    # ... no farther than the ramp from rest at half the planner's bound reaches
    a_ramp = 0.5 * c.global_planner.accel_norm_mps2
    assert a_ramp * horizon_s < speed_k  # the ramp does not reach the plan's speed
    travelled = np.sum(np.linalg.norm(np.diff(states[:, :n], axis=0), axis=1))
    assert travelled <= 0.5 * a_ramp * horizon_s**2 * 1.01
    # ... and not needlessly short of it: the ramp is scaled by the plan's own top
    # speed (about a third of the 0.2 m/s bound, which would give a third of this)
    assert speed_k < 0.4 * c.global_planner.bounds.max_speed_mps
    assert travelled >= 0.7 * 0.5 * a_ramp * horizon_s**2
    # and the local planner reaches it within the flight mode's acceleration
    est = c.estimator.estimate()
    plan = step.planner.plan(x_now, waypoint, est.named, prior, 0.0)
    assert plan.success, plan.message
    bound = step.planner.input_bound(est.named[0])
    assert np.all(np.abs(plan.inputs) <= bound * (1 + 1e-6) + 1e-9)
