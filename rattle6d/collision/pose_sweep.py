r"""Check of a sequence of poses (position and attitude) and of the motion between them.

The global planner moves one translational volume (see
:mod:`rattle6d.collision.robot_volume`); a local plan also rotates the robot.
Here every pose is checked with the *exact* collision parts at its attitude,
grown by the same inflation margin as the planner's volume, and the motion
between two consecutive poses (position interpolated linearly, attitude along
the shortest rotation) is covered by samples: every point of the robot moves
at most

.. math:: \delta = |\Delta p| + r\,\Delta\theta

between two poses (``r`` the largest distance of a part's hull point from
CM0), so with ``n`` samples every pose of the motion lies within
``delta / (2 n)`` of a sample, and a clearance above ``margin + delta / (2 n)``
at each sample proves the whole motion free by the margin - no thin wall can
be tunnelled (the argument of :mod:`rattle6d.collision.edge`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from rattle6d.collision.robot_volume import hull_points
from rattle6d.collision.world import CollisionWorld


def reach_of_parts_m(parts) -> float:
    """Largest distance from CM0 to a hull point of collision parts [m]."""
    return float(np.linalg.norm(hull_points(parts), axis=1).max())


def parts_reach_m(world: CollisionWorld) -> float:
    """Largest distance from CM0 to a hull point of the robot's exact parts [m]."""
    return reach_of_parts_m(world.parts)


def poses_are_free(
    world: CollisionWorld,
    positions_m: np.ndarray,
    rotations_world_body: np.ndarray,
    margin_m: float,
    step_m: float,
) -> bool:
    """Whether poses, and the motion between consecutive ones, keep the parts free by a margin.

    Args:
        world: Collision world holding the robot's exact parts.
        positions_m: CM0 positions, shape ``(n, 3)``.
        rotations_world_body: Attitudes, shape ``(n, 3, 3)``.
        margin_m: Clearance every pose must exceed [m] (the planner's inflation margin).
        step_m: Largest motion of any robot point between two samples [m].

    Returns:
        ``True`` when every sample is inside the centre region and free by its margin.
    """
    p = np.asarray(positions_m, dtype=float)
    R = np.asarray(rotations_world_body, dtype=float)
    reach = parts_reach_m(world)

    def free(q: np.ndarray, rot: np.ndarray, need: float) -> bool:
        if not world.in_center_region(float(q[0]), float(q[1]), float(q[2])):
            return False
        return world.parts_distance_m(q, rot) > need

    if len(p) == 1:
        return free(p[0], R[0], margin_m)
    for k in range(len(p) - 1):
        turn = Rotation.from_matrix(R[k].T @ R[k + 1]).as_rotvec()
        travel = float(np.linalg.norm(p[k + 1] - p[k])) + reach * float(np.linalg.norm(turn))
        n = max(1, math.ceil(travel / step_m))
        need = margin_m + travel / (2 * n)
        for j in range(n + 1):
            s = j / n
            rot = R[k] @ Rotation.from_rotvec(s * turn).as_matrix()
            if not free(p[k] + s * (p[k + 1] - p[k]), rot, need):
                return False
    return True
