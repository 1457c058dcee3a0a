"""Collision world against hand-computed cases: box vs box, keep-in union, keep-outs, cache."""

from __future__ import annotations

import math
from dataclasses import dataclass

import coal
import numpy as np
import pytest

from rattle6d.collision import (
    CollisionWorld,
    keep_in_complement,
    position_is_free_exact,
    robot_volume,
)
from rattle6d.collision.robot_volume import hull_points
from rattle6d.world import AlignedBox, BoxObstacle, SphereObstacle, World


@dataclass(frozen=True)
class Part:
    name: str
    geometry: coal.CollisionGeometry
    placement_in_body: np.ndarray


def cube_robot(side: float = 0.2) -> tuple[Part, ...]:
    return (Part("cube", coal.Box(side, side, side), np.eye(4)),)


BIG = AlignedBox((-5.0, -5.0, -5.0), (5.0, 5.0, 5.0))
REGION = AlignedBox((-3.0, -3.0, -1.0), (3.0, 3.0, 1.0))


def make_world(
    obstacles=(),
    keep_in=(BIG,),
    keep_out=(),
    parts=None,
    policy="fixed",
    mode="iss",
    margin=0.0,
    region=REGION,
    rotation=None,
):
    parts = parts or cube_robot()
    vol = robot_volume(parts, mode, policy, margin, rotation)
    return CollisionWorld(
        World(keep_in=tuple(keep_in), keep_out=tuple(keep_out), obstacles=tuple(obstacles)),
        vol,
        region,
        parts,
    )


def test_box_vs_box_distance_and_penetration():
    wall = BoxObstacle(center_m=(1.0, 0.0, 0.0), rpy_rad=(0.0, 0.0, 0.0), size_m=(0.2, 0.2, 0.2))
    w = make_world([wall])
    # gap = 1 - 0.1 (obstacle half) - 0.1 (robot half) - x
    assert w.distance_m(0.5, 0.0, 0.0) == pytest.approx(0.3, abs=1e-6)
    assert w.distance_m(0.0, 0.0, 0.0) == pytest.approx(0.8, abs=1e-6)
    assert w.is_free(0.79, 0.0, 0.0)
    assert w.distance_m(0.85, 0.0, 0.0) < 0.0
    assert not w.is_free(0.85, 0.0, 0.0)
    # diagonal offset: box-box distance is the Euclidean gap between the corners
    assert w.distance_m(0.5, 0.5, 0.0) == pytest.approx(math.hypot(0.3, 0.3), abs=1e-6)
    # margin grows the robot
    w2 = make_world([wall], margin=0.05)
    assert w2.distance_m(0.5, 0.0, 0.0) == pytest.approx(0.25, abs=1e-6)


def test_sphere_obstacle_and_any_attitude_volume():
    ball = SphereObstacle(center_m=(1.0, 0.0, 0.0), rpy_rad=(0.0, 0.0, 0.0), radius_m=0.2)
    w = make_world([ball], policy="any")
    r = math.sqrt(3) * 0.1  # bounding sphere of the 0.2 m cube
    assert w.distance_m(0.0, 0.0, 0.0) == pytest.approx(1.0 - 0.2 - r, abs=1e-6)
    # granite "any": a vertical cylinder of the cube's horizontal half diagonal
    wg = make_world([ball], policy="any", mode="granite")
    assert isinstance(wg.volume.shape, coal.Cylinder)
    assert wg.distance_m(0.0, 0.0, 0.0) == pytest.approx(1.0 - 0.2 - math.sqrt(2) * 0.1, abs=1e-6)


def test_fixed_volume_follows_the_held_attitude():
    long_box = (Part("bar", coal.Box(0.4, 0.1, 0.1), np.eye(4)),)
    wall = BoxObstacle(center_m=(1.0, 0.0, 0.0), rpy_rad=(0.0, 0.0, 0.0), size_m=(0.2, 2, 2))
    w0 = make_world([wall], parts=long_box)
    assert w0.distance_m(0.0, 0.0, 0.0) == pytest.approx(1.0 - 0.1 - 0.2, abs=1e-6)
    rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    w90 = make_world([wall], parts=long_box, rotation=rz)
    assert w90.distance_m(0.0, 0.0, 0.0) == pytest.approx(1.0 - 0.1 - 0.05, abs=1e-6)


def test_clearance_with_exact_parts_at_an_attitude():
    long_box = (Part("bar", coal.Box(0.4, 0.1, 0.1), np.eye(4)),)
    wall = BoxObstacle(center_m=(1.0, 0.0, 0.0), rpy_rad=(0.0, 0.0, 0.0), size_m=(0.2, 2, 2))
    w = make_world([wall], parts=long_box)
    c0 = w.clearance((0.2, 0.0, 0.0), np.eye(3))
    assert c0.distance_m == pytest.approx(0.5, abs=1e-6)
    assert c0.point_robot_m[0] == pytest.approx(0.4, abs=1e-6)
    assert c0.point_world_m[0] == pytest.approx(0.9, abs=1e-6)
    rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    assert w.clearance((0.2, 0.0, 0.0), rz).distance_m == pytest.approx(0.65, abs=1e-6)
    assert w.clearance((0.2, 0.0, 0.0)).distance_m == pytest.approx(0.5, abs=1e-6)


# L-shaped keep-in: A = [0, 2] x [0, 1], B = [1, 2] x [0, 3] (z in [-1, 1]).
L_SHAPE = (
    AlignedBox((0.0, 0.0, -1.0), (2.0, 1.0, 1.0)),
    AlignedBox((1.0, 0.0, -1.0), (2.0, 3.0, 1.0)),
)
L_REGION = AlignedBox((0.0, 0.0, 0.0), (2.0, 3.0, 0.0))


@pytest.mark.parametrize(
    ("x", "y", "free", "distance"),
    [
        (0.5, 0.5, True, 0.4),  # inside A, 0.4 from three walls
        (1.5, 2.5, True, 0.4),  # inside B
        (1.15, 1.15, True, 0.05),  # just inside B, near the inner corner
        (0.95, 1.05, False, None),  # sticks out across the inner corner (outside the union)
        (0.05, 0.5, False, None),  # crosses the x = 0 boundary
        (1.5, 0.95, True, 0.4),  # across the A/B seam: inside the union, not in one box
    ],
)
def test_inside_outside_the_keep_in_union(x, y, free, distance):
    w = make_world(keep_in=L_SHAPE, region=L_REGION)
    assert w.is_free(x, y, 0.0) is free
    assert position_is_free_exact(w, (x, y, 0.0)) is free
    if distance is not None:
        assert w.distance_m(x, y, 0.0) == pytest.approx(distance, abs=1e-6)


def test_seam_between_keep_in_boxes_is_not_a_wall():
    # the robot straddles the A/B boundary at x = 1 while inside A's y range
    w = make_world(keep_in=L_SHAPE, region=L_REGION)
    assert w.is_free(1.0, 0.5, 0.0)


def test_centre_outside_the_region_is_refused():
    w = make_world(keep_in=L_SHAPE, region=L_REGION)
    assert not w.is_free(2.5, 0.5, 0.0)
    assert not w.is_free(0.5, 0.5, 0.2)


def test_keep_out_box():
    ko = AlignedBox((0.5, -0.5, -0.5), (0.6, 0.5, 0.5))
    w = make_world(keep_out=[ko])
    assert w.distance_m(0.0, 0.0, 0.0) == pytest.approx(0.4, abs=1e-6)
    assert not w.is_free(0.45, 0.0, 0.0)


def test_complement_is_exact():
    region = AlignedBox((-0.5, -0.5, -1.5), (2.5, 3.5, 1.5))
    walls = keep_in_complement(L_SHAPE, region)
    vol = lambda b: float(np.prod(np.subtract(b.max_m, b.min_m)))  # noqa: E731
    union = 2 * 1 * 2 + 1 * 2 * 2
    assert sum(vol(b) for b in walls) == pytest.approx(vol(region) - union)
    rng = np.random.default_rng(3)
    pts = rng.uniform(region.min_m, region.max_m, size=(4000, 3))
    in_union = np.any([b.contains(pts) for b in L_SHAPE], axis=0)
    in_walls = np.any([b.contains(pts) for b in walls], axis=0)
    assert np.all(in_union != in_walls)


def test_cached_answers_equal_exact_answers():
    rng = np.random.default_rng(0)
    obstacles = [
        SphereObstacle(
            center_m=tuple(rng.uniform(-2, 2, 3) * [1, 1, 0.3]),
            rpy_rad=(0.0, 0.0, 0.0),
            radius_m=float(rng.uniform(0.1, 0.3)),
        )
        for _ in range(12)
    ]
    w = make_world(obstacles)
    exact = make_world(obstacles)
    p = np.zeros(3)
    disagreements = 0
    for _ in range(3000):  # a random walk, so the cache is exercised
        p = np.clip(p + rng.normal(0, 0.03, 3), [-3, -3, -1], [3, 3, 1])
        margin = float(rng.uniform(0.0, 0.05))
        fast = w.is_free(*p, margin_m=margin)
        slow = exact.distance_m(*p) > margin
        disagreements += fast != slow
    assert disagreements == 0
    assert w.distance_queries < 3000  # the cache answered part of the queries


def test_volume_holds_every_part_of_the_real_robot(iss_robot, granite_robot):
    for robot, mode in ((iss_robot, "iss"), (granite_robot, "granite")):
        parts = robot.collision_parts
        pts = hull_points(parts)
        fixed = robot_volume(parts, mode, "fixed")
        lo = np.asarray(fixed.offset_world_m) - fixed.half_extent_m
        hi = np.asarray(fixed.offset_world_m) + fixed.half_extent_m
        assert np.all(pts >= lo - 1e-12) and np.all(pts <= hi + 1e-12)
        anyv = robot_volume(parts, mode, "any")
        if mode == "iss":
            assert anyv.shape.radius >= robot.bounding_radius_m - 1e-9 - 0.0
            assert np.all(np.linalg.norm(pts, axis=1) <= anyv.shape.radius + 1e-12)
        else:
            assert np.all(np.hypot(pts[:, 0], pts[:, 1]) <= anyv.shape.radius + 1e-12)


def test_exact_parts_clearance_bounds_the_planning_volume():
    from pathlib import Path

    from rattle6d.loop.components import scenario_collision_world
    from rattle6d.scenario import load_scenario

    s = load_scenario(Path(__file__).resolve().parents[2] / "scenarios" / "iss_jpm_cargo.toml")
    w = scenario_collision_world(s, margin_m=0.0)
    rng = np.random.default_rng(5)
    lo, hi = np.asarray(w.center_region.min_m), np.asarray(w.center_region.max_m)
    free = 0
    for p in rng.uniform(lo, hi, size=(80, 3)):
        d = w.distance_m(*p)
        if d > 0.0:  # (penetration depths are not ordered by containment)
            free += 1
            assert w.clearance(p, np.eye(3)).distance_m >= d - 1e-9  # volume holds the parts
    assert free >= 10
    c = w.clearance(s.start.position_m, np.eye(3))
    gap = np.subtract(c.point_world_m, c.point_robot_m)
    assert np.linalg.norm(gap) == pytest.approx(c.distance_m, abs=1e-6)
