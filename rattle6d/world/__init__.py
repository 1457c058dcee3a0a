"""The robot's world: keep-in / keep-out zones, obstacles, NASA zone files, clutter."""

from rattle6d.world.clutter import generate_obstacles
from rattle6d.world.endpoints import Goal, StartState
from rattle6d.world.geometry import (
    AlignedBox,
    BoxObstacle,
    CylinderObstacle,
    EllipsoidObstacle,
    Obstacle,
    RandomObstacles,
    SphereObstacle,
    Vec3,
    World,
    rotation_from_rpy,
)
from rattle6d.world.zones import ZoneFile, load_zone_file

__all__ = [
    "AlignedBox",
    "BoxObstacle",
    "CylinderObstacle",
    "EllipsoidObstacle",
    "Goal",
    "Obstacle",
    "RandomObstacles",
    "SphereObstacle",
    "StartState",
    "Vec3",
    "World",
    "ZoneFile",
    "generate_obstacles",
    "load_zone_file",
    "rotation_from_rpy",
]
