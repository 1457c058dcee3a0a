"""Coal shapes and poses of the scenario's obstacles and zone boxes."""

from __future__ import annotations

import coal
import numpy as np

from rattle6d.world.geometry import (
    AlignedBox,
    BoxObstacle,
    CylinderObstacle,
    EllipsoidObstacle,
    Obstacle,
    SphereObstacle,
)


def obstacle_object(obstacle: Obstacle) -> coal.CollisionObject:
    """Coal collision object of an obstacle, posed in the world."""
    if isinstance(obstacle, BoxObstacle):
        shape: coal.CollisionGeometry = coal.Box(*obstacle.size_m)
    elif isinstance(obstacle, SphereObstacle):
        shape = coal.Sphere(obstacle.radius_m)
    elif isinstance(obstacle, EllipsoidObstacle):
        shape = coal.Ellipsoid(*obstacle.radii_m)
    elif isinstance(obstacle, CylinderObstacle):
        shape = coal.Cylinder(obstacle.radius_m, obstacle.length_m)
    else:  # pragma: no cover - the union above is exhaustive
        raise TypeError(f"unknown obstacle type {type(obstacle).__name__}")
    pose = coal.Transform3s(obstacle.rotation, np.asarray(obstacle.center_m, dtype=float))
    obj = coal.CollisionObject(shape, pose)
    obj.computeAABB()
    return obj


def box_object(box: AlignedBox) -> coal.CollisionObject:
    """Coal collision object of an axis-aligned box (keep-out zone or keep-in wall)."""
    obj = coal.CollisionObject(
        coal.Box(*box.size_m), coal.Transform3s(np.eye(3), np.asarray(box.center_m))
    )
    obj.computeAABB()
    return obj
