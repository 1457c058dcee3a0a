"""Collision layer: Coal shapes of robot and world, keep-in walls, edge checks, clearance."""

from rattle6d.collision.build import build_collision_world, center_region
from rattle6d.collision.edge import check_period_s, is_motion_free, max_step_m, sweep_margin_m
from rattle6d.collision.keep_in import keep_in_complement
from rattle6d.collision.robot_volume import (
    CollisionPartLike,
    RobotVolume,
    hull_points,
    part_hull_points,
    robot_volume,
)
from rattle6d.collision.shapes import box_object, obstacle_object
from rattle6d.collision.world import Clearance, CollisionWorld, position_is_free_exact

__all__ = [
    "Clearance",
    "CollisionPartLike",
    "CollisionWorld",
    "RobotVolume",
    "box_object",
    "build_collision_world",
    "center_region",
    "check_period_s",
    "hull_points",
    "is_motion_free",
    "keep_in_complement",
    "max_step_m",
    "obstacle_object",
    "part_hull_points",
    "position_is_free_exact",
    "robot_volume",
    "sweep_margin_m",
]
