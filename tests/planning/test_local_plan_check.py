"""Local-plan check at the planned attitudes: catches what the start-attitude volume misses."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pytest

from rattle6d.collision import CollisionWorld, robot_volume
from rattle6d.collision.pose_sweep import poses_are_free
from rattle6d.loop.components import build_global_planner, scenario_parts
from rattle6d.planning.local_plan_check import local_plan_is_free
from rattle6d.scenario import load_scenario
from rattle6d.world import AlignedBox, BoxObstacle, World

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@dataclass(frozen=True)
class Part:
    name: str
    geometry: coal.CollisionGeometry
    placement_in_body: np.ndarray


@pytest.fixture(scope="module")
def granite():
    s = load_scenario(SCENARIOS / "granite_payload.toml")
    return s, build_global_planner(s, scenario_parts(s))


def full_states(xy, yaw):
    return np.array([[x, y, a, 0.0, 0.0, 0.0] for (x, y), a in zip(xy, yaw, strict=True)])


def test_the_global_plan_at_the_start_attitude_passes(granite):
    s, kp = granite
    plan = kp.solve(s.start.position_m, s.start.velocity_mps, s.goal, seed=1)
    xy = plan.waypoints[:, :2]
    assert local_plan_is_free(kp, full_states(xy, np.zeros(len(xy))))


def test_a_rotation_the_start_attitude_box_misses_is_caught(granite):
    _, kp = granite
    # 0.7 m from the table centre, the start-attitude box (+ margin) is free...
    assert kp.collision.is_free(0.7, 0.0, kp.z_plane_m)
    assert local_plan_is_free(kp, full_states([(0.7, 0.0), (0.7, 0.0)], [0.0, 0.0]))
    # ...but yawed by 90 degrees the payload (beside CM0) swings off the table
    turned = full_states([(0.7, 0.0), (0.7, 0.0)], [0.0, math.pi / 2])
    assert not local_plan_is_free(kp, turned)


def test_no_pose_sequence_tunnels_through_a_thin_wall():
    wall = BoxObstacle(center_m=(0.5, 0.0, 0.0), rpy_rad=(0.0, 0.0, 0.0), size_m=(0.001, 4, 4))
    parts = (Part("cube", coal.Box(0.02, 0.02, 0.02), np.eye(4)),)
    world = CollisionWorld(
        World(keep_in=(AlignedBox((-5, -5, -5), (5, 5, 5)),), obstacles=(wall,)),
        robot_volume(parts, "iss", "fixed"),
        AlignedBox((-2, -2, -1), (2, 2, 1)),
        parts,
    )
    eye = np.stack([np.eye(3)] * 2)
    across = np.array([[0.35, 0.0, 0.0], [0.65, 0.0, 0.0]])  # both ends 14 cm from the wall
    assert world.clearance(across[0], np.eye(3)).distance_m > 0.1
    assert world.clearance(across[1], np.eye(3)).distance_m > 0.1
    assert not poses_are_free(world, across, eye, 0.0, step_m=0.5)  # one sample per end
    along = np.array([[0.35, -0.5, 0.0], [0.35, 0.5, 0.0]])
    assert poses_are_free(world, along, eye, 0.0, step_m=0.1)


def test_parts_distance_is_the_clearance(granite):
    _, kp = granite
    rng = np.random.default_rng(1)
    for _ in range(20):
        p = np.array([*rng.uniform(-0.8, 0.8, 2), kp.z_plane_m])
        a = rng.uniform(-np.pi, np.pi)
        R = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        assert kp.collision.parts_distance_m(p, R) == pytest.approx(
            kp.collision.clearance(p, R).distance_m,
            abs=1e-6,  # GJK tolerance
        )
