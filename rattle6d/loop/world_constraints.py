"""Scenario world -> smooth constraints of the local planner, and an exact plan check.

The smooth constraints (:mod:`rattle6d.planning.local.constraints`) keep CM0 in
the global planner's centre region and out of every obstacle grown by the
robot's footprint radius; they are not exact. Every returned local plan is
therefore re-checked with the exact robot parts at the planned attitudes
(:func:`rattle6d.planning.local_plan_check.local_plan_is_free`) before the loop
uses it.
"""

from __future__ import annotations

import numpy as np

from rattle6d.planning.local.constraints import (
    BoxKeepIn,
    BoxKeepOut,
    CylinderKeepOut,
    EllipsoidKeepOut,
    sphere_keep_out,
)
from rattle6d.world.geometry import (
    BoxObstacle,
    CylinderObstacle,
    EllipsoidObstacle,
    SphereObstacle,
    rotation_from_rpy,
)


def local_constraints(world, region, dim: int, radius_m: float) -> list:
    """Smooth constraints for the local planner in planner coordinates (2-D or 3-D)."""
    cons: list = [BoxKeepIn(np.asarray(region.min_m[:dim]), np.asarray(region.max_m[:dim]))]
    for ob in world.obstacles:
        c = np.asarray(ob.center_m[:dim], dtype=float)
        if isinstance(ob, SphereObstacle):
            cons.append(sphere_keep_out(c, ob.radius_m + radius_m))
            continue
        rot = rotation_from_rpy(ob.rpy_rad)
        if isinstance(ob, BoxObstacle) and _axis_aligned(rot):
            half = np.abs(rot) @ (np.asarray(ob.size_m) / 2)
            cons.append(BoxKeepOut(c - half[:dim] - radius_m, c + half[:dim] + radius_m))
        elif isinstance(ob, EllipsoidObstacle | BoxObstacle):
            half = (
                np.asarray(ob.radii_m)
                if isinstance(ob, EllipsoidObstacle)
                else np.asarray(ob.size_m) / 2 * np.sqrt(dim)
            )  # box inside this ellipsoid
            if dim == 2:
                cons.append(EllipsoidKeepOut(c, half[:2] + radius_m, rot[:2, :2]))
            else:
                cons.append(EllipsoidKeepOut(c, half + radius_m, rot))
        elif isinstance(ob, CylinderObstacle):
            kwargs = {} if dim == 2 else {"axis": rot[:, 2]}
            cons.append(
                CylinderKeepOut(c, ob.radius_m + radius_m, ob.length_m / 2 + radius_m, **kwargs)
            )
    return cons


def _axis_aligned(rot: np.ndarray) -> bool:
    """Whether a rotation only permutes / flips the axes."""
    return bool(np.allclose(np.abs(rot), np.round(np.abs(rot)), atol=1e-9))


def inflation_radius_m(robot, dim: int) -> float:
    """Inflation of the smooth obstacle constraints: the robot's half width.

    The half of the narrowest side of the robot's footprint box (centred on CM0):
    less conservative than the bounding radius, so narrow passages that the
    exact global planner found stay open; the exact Coal re-check of every plan
    (:func:`plan_is_free`) keeps it safe.
    """
    corners = robot.collision_corners_in_body
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    return float(np.min(np.minimum(-lo[:dim], hi[:dim])))
