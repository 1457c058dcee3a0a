"""Global planner: solved plans re-validated independently, determinism, failures, replanning."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from kinorrt_checks import independent_check

from rattle6d.loop.components import build_global_planner, plan_scenario, scenario_parts
from rattle6d.planning import PlanStatus
from rattle6d.scenario import load_scenario
from rattle6d.world import BoxObstacle, CylinderObstacle

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.fixture(scope="module")
def granite():
    s = load_scenario(SCENARIOS / "granite_payload.toml")
    return s, scenario_parts(s)


@pytest.fixture(scope="module")
def granite_plan(granite):
    s, parts = granite
    return plan_scenario(s, seed=1, parts=parts)


def test_granite_payload_plan_is_valid_state_by_state_and_edge_by_edge(granite, granite_plan):
    s, parts = granite
    plan = granite_plan
    assert plan.status is PlanStatus.SOLVED and plan.solved
    assert plan.planner == "rrt" and plan.seed == 1
    independent_check(plan, s, parts)
    assert plan.min_clearance_m > 0.0
    assert (
        plan.path_length_m
        >= np.linalg.norm(np.subtract(s.goal.position_m, s.start.position_m)) - 0.05
    )
    # force bound: 0.4 N per body axis -> 0.4 / sqrt(2) per world axis (any attitude)
    assert plan.force_bound_N == pytest.approx(0.4 / np.sqrt(2))
    assert plan.mass_kg == s.estimator.initial_guess["m"]


def test_waypoints_are_resampled_at_the_period(granite, granite_plan):
    s, _ = granite
    plan = granite_plan
    t = plan.waypoint_times_s
    assert t[0] == 0.0 and t[-1] == pytest.approx(plan.duration_s)
    assert np.allclose(np.diff(t)[:-1], s.global_planner.waypoint_period_s)
    assert 0.0 < t[-1] - t[-2] <= s.global_planner.waypoint_period_s + 1e-9
    for ti, w in zip(t, plan.waypoints, strict=True):
        np.testing.assert_allclose(w, plan.state_at(ti), atol=1e-12)
    np.testing.assert_allclose(plan.waypoints[0], plan.states[0])
    np.testing.assert_allclose(plan.waypoints[-1], plan.states[-1], atol=1e-9)


def test_iss_plan_is_valid_in_6dof():
    s = load_scenario(SCENARIOS / "iss_jpm_cargo.toml")
    parts = scenario_parts(s)
    plan = plan_scenario(s, seed=2, parts=parts)
    assert plan.solved, plan.message
    assert plan.states.shape[1] == 6 and plan.controls_N.shape[1] == 3
    assert plan.force_bound_N <= 0.41 / np.sqrt(3) + 1e-12
    independent_check(plan, s, parts, travel_m=0.01)


def test_same_seed_same_plan_other_seed_other_plan(granite, granite_plan):
    s, parts = granite
    again = plan_scenario(s, seed=1, parts=parts)
    np.testing.assert_array_equal(again.states, granite_plan.states)
    np.testing.assert_array_equal(again.durations_s, granite_plan.durations_s)
    other = plan_scenario(s, seed=2, parts=parts)
    assert other.solved
    assert other.states.shape != granite_plan.states.shape or not np.array_equal(
        other.states, granite_plan.states
    )


def test_start_cut_off_from_goal_is_a_clear_failure(granite):
    s, parts = granite
    wall = BoxObstacle(
        center_m=(0.0, 0.1, 0.0), rpy_rad=(0.0, 0.0, 0.0), size_m=(2.2, 0.04, 2.0), name="splitter"
    )
    blocked = dataclasses.replace(
        s, world=dataclasses.replace(s.world, obstacles=(*s.world.obstacles, wall))
    )
    plan = plan_scenario(blocked, time_limit_s=0.5, parts=parts)
    assert plan.status is PlanStatus.TIMEOUT and not plan.solved
    assert "cut off" in plan.message
    assert plan.waypoints.size == 0 and plan.duration_s == 0.0
    assert plan.to_dict()["solved"] is False


def test_refused_start_and_goal(granite):
    s, parts = granite
    kp = build_global_planner(s, parts)
    too_fast = kp.solve((0.0, 0.6), (0.3, 0.0), s.goal)
    assert too_fast.status is PlanStatus.INVALID_START and "speed" in too_fast.message
    # point free, but the payload (0.3 m beside CM0) would leave the table
    off_table = kp.solve((0.0, -0.8), (0.0, 0.0), s.goal)
    assert off_table.status is PlanStatus.INVALID_START and "not free" in off_table.message
    bad_goal = dataclasses.replace(s.goal, position_m=(0.79, -0.75, 0.0))  # payload off table
    plan = kp.solve(s.start.position_m, s.start.velocity_mps, bad_goal)
    assert plan.status is PlanStatus.INVALID_GOAL


def test_replan_from_a_moving_state_around_a_new_obstacle(granite):
    s, parts = granite
    # the raw plain-RRT plan wanders: an obstacle on it 0.8 of the way is far enough ahead
    # (and clear of the goal); the replan is the default one, guided
    raw = dataclasses.replace(
        s,
        global_planner=dataclasses.replace(
            s.global_planner, smoothing=False, guide_bias=0.0, restart_validity_checks=0
        ),
    )
    old = plan_scenario(raw, seed=1, parts=parts)
    T = old.duration_s
    current = old.state_at(0.2 * T)
    blocker_at = old.state_at(0.8 * T)[:2]  # far enough ahead to avoid it
    new = CylinderObstacle(
        center_m=(float(blocker_at[0]), float(blocker_at[1]), 0.0),
        rpy_rad=(0.0, 0.0, 0.0),
        radius_m=0.06,
        length_m=2.0,
        name="new",
    )
    on = dataclasses.replace(
        s, global_planner=dataclasses.replace(s.global_planner, smoothing=True)
    )
    kp = build_global_planner(on, parts)
    assert (
        kp.with_changes(extra_obstacles=[new]).collision.distance_m(
            float(blocker_at[0]), float(blocker_at[1]), 0.0
        )
        < 0.0
    )  # old plan now collides
    plan = kp.with_changes(extra_obstacles=[new], mass_kg=2 * old.mass_kg).solve(
        current[:2], current[2:], s.goal, seed=3, time_limit_s=5.0
    )
    assert plan.solved, plan.message
    assert plan.extras["smoothing"]["status"] == "smoothed"  # post-processed from a moving start
    assert plan.mass_kg == 2 * old.mass_kg
    np.testing.assert_allclose(plan.states[0], current, atol=1e-12)
    moved = dataclasses.replace(
        s,
        start=dataclasses.replace(
            s.start,
            position_m=(float(current[0]), float(current[1]), 0.0),
            velocity_mps=(float(current[2]), float(current[3]), 0.0),
        ),
    )
    independent_check(plan, moved, parts, obstacles=(*s.world.obstacles, new))


@pytest.mark.parametrize("name", ["kpiece", "est"])
def test_other_ompl_planners_are_selectable(granite, name):
    s, parts = granite
    plan = plan_scenario(s, planner=name, seed=1, time_limit_s=1.0, parts=parts)
    assert plan.planner == name
    assert plan.status in (PlanStatus.SOLVED, PlanStatus.TIMEOUT)
    if plan.solved:
        independent_check(plan, s, parts, travel_m=0.01)
