"""Corridor guide and restarts of the global planner: a two-hatch world, determinism, checks."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pytest
from kinorrt_checks import independent_check

from rattle6d.collision.reachability import ball_chain, balls_join
from rattle6d.planning import KinoPlanner
from rattle6d.planning.global_settings import GlobalPlannerSettings
from rattle6d.planning.guide import corridor_guide
from rattle6d.planning.restarts import attempt_seed
from rattle6d.scenario import load_scenario
from rattle6d.world import AlignedBox, BoxObstacle, World
from rattle6d.world.endpoints import Goal

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@dataclass(frozen=True)
class Part:
    name: str
    geometry: coal.CollisionGeometry
    placement_in_body: np.ndarray


def _box(center, size) -> AlignedBox:
    c, h = np.asarray(center, dtype=float), 0.5 * np.asarray(size, dtype=float)
    return AlignedBox(tuple(c - h), tuple(c + h))  # type: ignore[arg-type]


#: Three 2 m modules joined by two 0.5 m square hatches, 0.4 m deep, at right angles:
#: A (x 0..2) -> hatch along x -> B -> hatch along y -> C; a 0.3 m cube (0.34 m with the
#: planner's margin) clears a hatch by 8 cm per side.
TWO_HATCHES = World(
    keep_in=(
        AlignedBox((0.0, 0.0, 0.0), (2.0, 2.0, 2.0)),
        _box((2.2, 0.4, 1.0), (0.4, 0.5, 0.5)),
        AlignedBox((2.4, 0.0, 0.0), (4.4, 3.0, 2.0)),
        _box((4.0, 3.2, 1.0), (0.5, 0.4, 0.5)),
        AlignedBox((3.0, 3.4, 0.0), (5.0, 5.4, 2.0)),
    )
)
START_M = (0.5, 1.5, 1.0)
GOAL = Goal(position_m=(4.5, 4.9, 1.0), tolerance_m=0.1)
CUBE = (Part("cube", coal.Box(0.3, 0.3, 0.3), np.eye(4)),)


@pytest.fixture(scope="module")
def scenario():
    """An ISS scenario moved into the two-hatch world (limits and flight mode kept)."""
    s = load_scenario(SCENARIOS / "iss_node2_to_jpm.toml")
    return dataclasses.replace(
        s,
        world=TWO_HATCHES,
        start=dataclasses.replace(s.start, position_m=START_M),
        goal=GOAL,
    )


def _planner(scenario, **changes) -> KinoPlanner:
    settings = dataclasses.replace(
        GlobalPlannerSettings(), time_limit_s=120.0, bounds_min_m=None, bounds_max_m=None
    )
    settings = dataclasses.replace(settings, **changes)
    return KinoPlanner(TWO_HATCHES, CUBE, "iss", scenario.limits, settings, 10.0)


@pytest.fixture(scope="module")
def guided(scenario):
    kp = _planner(scenario)
    return kp, kp.solve(START_M, (0.0, 0.0, 0.0), GOAL, seed=3)


def test_the_ball_chain_is_a_chain_of_overlapping_free_balls(scenario):
    kp = _planner(scenario)
    c = 0.02
    chain = ball_chain(kp.collision, START_M, GOAL.position_m, clearance_m=c, cell_m=0.05)
    assert chain is not None and balls_join(kp.collision, START_M, GOAL.position_m)
    np.testing.assert_array_equal(chain.centers_m[0], START_M)
    np.testing.assert_array_equal(chain.centers_m[-1], GOAL.position_m)
    gaps = np.linalg.norm(np.diff(chain.centers_m, axis=0), axis=1)
    assert np.all(chain.radii_m[:-1] + chain.radii_m[1:] > gaps)
    assert np.all(chain.radii_m > 0.0)
    # independent: the cube grown by the planner's margin and by c, at points of every
    # segment of the chain's polyline, lies inside the union of the keep-in boxes (a grid
    # of 7 x 7 x 7 points of it, each inside some box)
    half = 0.15 + kp.settings.inflation_margin_m + c - 1e-6
    grid = np.stack(np.meshgrid(*[np.linspace(-half, half, 7)] * 3), axis=-1).reshape(-1, 3)
    for a, b in zip(chain.centers_m[:-1], chain.centers_m[1:], strict=True):
        for t in np.linspace(0.0, 1.0, 4):
            pts = a + t * (b - a) + grid
            inside = np.any([k.contains(pts) for k in TWO_HATCHES.keep_in], axis=0)
            assert np.all(inside), f"chain point {a + t * (b - a)} is not free by {c} m"
    # the same search on a lattice in the plane z = 1 (as on the granite table)
    flat = ball_chain(kp.collision, START_M, GOAL.position_m, clearance_m=c, dim=2)
    assert flat is not None and np.all(flat.centers_m[:, 2] == 1.0)


def test_a_guided_plan_crosses_both_hatches_and_passes_the_independent_check(scenario, guided):
    _, plan = guided
    assert plan.solved, plan.message
    assert plan.extras["guide"]["found"] and plan.extras["guide"]["time_s"] >= 0.0
    independent_check(plan, scenario, CUBE)
    assert plan.min_clearance_m > 0.0
    assert np.linalg.norm(plan.states[-1, :3] - GOAL.position_m) < GOAL.tolerance_m
    # it went through both hatches: from x < 2 to x > 2.4, then from y < 3 to y > 3.4
    assert plan.states[0, 0] < 2.0 and plan.states[-1, 1] > 3.4


def test_the_guided_plan_is_the_same_bit_for_bit_under_the_same_seed(scenario, guided):
    _, plan = guided
    again = _planner(scenario).solve(START_M, (0.0, 0.0, 0.0), GOAL, seed=3)
    assert again.solved
    np.testing.assert_array_equal(again.states, plan.states)
    np.testing.assert_array_equal(again.controls_N, plan.controls_N)
    np.testing.assert_array_equal(again.durations_s, plan.durations_s)
    assert again.extras["attempts"] == plan.extras["attempts"]


def test_the_guide_needs_far_less_work_than_the_plain_rrt(scenario, guided):
    _, plan = guided
    work = plan.extras["validity_checks"]
    # plain RRT, one attempt, the same seed and a budget of a few guided solves' work: it
    # either fails (a slower machine does even less work) or needs much more work
    plain = _planner(scenario, guide_bias=0.0, restart_validity_checks=0, time_limit_s=10.0).solve(
        START_M, (0.0, 0.0, 0.0), GOAL, seed=3
    )
    assert not plain.solved or plain.extras["validity_checks"] > 3 * work


def test_restarts_are_capped_by_work_and_deterministic(scenario):
    kp = _planner(scenario)
    first = kp.solve(START_M, (0.0, 0.0, 0.0), GOAL, seed=4)
    again = kp.solve(START_M, (0.0, 0.0, 0.0), GOAL, seed=4)
    assert first.solved, first.message
    assert first.extras["attempts"] > 1  # seed 4 alone does not make it in 150000 checks
    assert first.extras["attempts"] == again.extras["attempts"]
    assert first.extras["attempt_seed"] == attempt_seed(4, first.extras["attempts"] - 1)
    assert first.extras["guided"] == ((first.extras["attempts"] - 1) % 2 == 0)
    np.testing.assert_array_equal(first.states, again.states)
    independent_check(first, scenario, CUBE)


def test_attempt_seeds_are_the_seed_then_distinct_valid_seeds():
    assert attempt_seed(7, 0) == 7
    seeds = [attempt_seed(7, k) for k in range(50)]
    assert len(set(seeds)) == 50 and all(1 <= s <= 2**31 - 1 for s in seeds)
    assert seeds == [attempt_seed(7, k) for k in range(50)]
    assert attempt_seed(8, 1) != attempt_seed(7, 1)


def test_no_chain_means_no_guide_and_the_plain_rrt(scenario):
    kp = _planner(scenario)
    walled = kp.with_changes(
        extra_obstacles=[
            BoxObstacle(center_m=(2.2, 0.4, 1.0), rpy_rad=(0.0, 0.0, 0.0), size_m=(0.1, 0.6, 0.6))
        ]
    )
    guide = corridor_guide(walled, START_M, GOAL.position_m)
    assert not guide.found and guide.to_dict()["balls"] == 0
    plan = walled.solve(START_M, (0.0, 0.0, 0.0), GOAL, seed=1, time_limit_s=2.0)
    assert not plan.solved and not plan.extras["guide"]["found"]
    assert plan.extras["attempts"] >= 1 and not plan.extras["guided"]
