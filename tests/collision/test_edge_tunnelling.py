"""Edge checking: no motion tunnels through a thin wall; the resolution follows speed and size."""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pytest

from rattle6d.collision import (
    CollisionWorld,
    check_period_s,
    is_motion_free,
    max_step_m,
    robot_volume,
    sweep_margin_m,
)
from rattle6d.world import AlignedBox, BoxObstacle, World


@dataclass(frozen=True)
class Part:
    name: str
    geometry: coal.CollisionGeometry
    placement_in_body: np.ndarray


def thin_wall_world(robot_side: float = 0.02) -> CollisionWorld:
    wall = BoxObstacle(center_m=(0.5, 0.0, 0.0), rpy_rad=(0.0, 0.0, 0.0), size_m=(0.001, 4, 4))
    parts = (Part("cube", coal.Box(robot_side, robot_side, robot_side), np.eye(4)),)
    world = World(keep_in=(AlignedBox((-5, -5, -5), (5, 5, 5)),), obstacles=(wall,))
    return CollisionWorld(
        world, robot_volume(parts, "iss", "fixed"), AlignedBox((-2, -2, -1), (2, 2, 1)), parts
    )


def straight(v: float, a: float = 0.0, y: float = 0.0):
    def state_at(t: float):
        return (v * t + 0.5 * a * t * t, y, 0.0), abs(v + a * t)

    return state_at


def test_a_naive_point_check_tunnels_and_the_edge_check_does_not():
    w = thin_wall_world()
    period = 0.55  # 0.11 m of travel per check at 0.2 m/s, robot 2 cm, wall 1 mm at x = 0.5
    samples = [straight(0.2)(k * period)[0] for k in range(9)]  # x = 0, 0.11, .. 0.88
    assert all(w.distance_m(*p) > 0.0 for p in samples)  # every sample misses the wall
    assert not is_motion_free(w, straight(0.2), 8 * period, period, max_accel_mps2=0.0)


def test_a_motion_that_stops_short_of_the_wall_is_free():
    w = thin_wall_world()
    # decelerating from 0.2 m/s at 0.05 m/s^2: stops after 0.4 m, 0.09 m short of the wall
    assert is_motion_free(w, straight(0.2, -0.05), 4.0, 0.5, max_accel_mps2=0.05)


def test_parallel_motion_is_free():
    w = thin_wall_world()

    def along(t):
        return (0.3, -1.0 + 0.2 * t, 0.0), 0.2

    assert is_motion_free(w, along, 10.0, 0.5, max_accel_mps2=0.0)


@pytest.mark.parametrize("speed", [0.02, 0.2, 0.4])
def test_period_bounds_the_travel_between_checks(speed):
    a = 0.02
    h = check_period_s(0.05, speed, a)
    assert (speed + a * h) * h == pytest.approx(0.05)
    # the margin covers half the interval travel at the fastest speed in it
    assert sweep_margin_m(speed, a, h) == pytest.approx(0.5 * h * (speed + a * h))


def test_resolution_is_tied_to_robot_size():
    small = robot_volume((Part("c", coal.Box(0.02, 0.02, 0.02), np.eye(4)),), "iss", "fixed")
    big = robot_volume((Part("c", coal.Box(0.4, 0.4, 0.4), np.eye(4)),), "iss", "fixed")
    assert max_step_m(small, 0.08) == pytest.approx(0.005)
    assert max_step_m(big, 0.08) == pytest.approx(0.08)
