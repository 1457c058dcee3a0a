r"""Edge checking: validity along a motion at a resolution tied to speed and robot size.

A motion whose speed never exceeds ``v`` is checked at instants ``h`` apart with
``v h <= step``. Every point of the motion lies within ``step / 2`` of one of
the checked positions (it is at most ``v t`` from the previous one and
``v (h - t)`` from the next), so checking a robot volume grown by
``step / 2`` (:func:`sweep_margin_m`) at those positions covers the swept
volume: no motion can tunnel through a wall, however thin.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from rattle6d.collision.robot_volume import RobotVolume
from rattle6d.collision.world import CollisionWorld


def max_step_m(volume: RobotVolume, edge_resolution_m: float) -> float:
    """Largest travel between two checked states [m].

    At most ``edge_resolution_m`` and at most a quarter of the robot volume's
    smallest half extent, so it scales down with the robot.
    """
    return min(edge_resolution_m, 0.25 * min(volume.half_extent_m))


def sweep_margin_m(step_m: float) -> float:
    """Growth of the robot volume that makes checks every ``step_m`` of travel continuous [m]."""
    return 0.5 * step_m


def check_period_s(step_m: float, max_speed_mps: float) -> float:
    """Time between checks so that at most ``step_m`` is travelled at ``max_speed_mps`` [s]."""
    return step_m / max_speed_mps


def is_motion_free(world: CollisionWorld, position_at: Callable[[float], Sequence[float]],
                   duration_s: float, max_speed_mps: float, step_m: float) -> bool:
    """Check a motion at a period that bounds the travel between checks by ``step_m``.

    ``world``'s volume must include :func:`sweep_margin_m` of ``step_m`` for the
    check to cover the continuous motion; ``max_speed_mps`` must bound the speed.

    Args:
        world: Collision world.
        position_at: CM0 position at time ``t`` in ``[0, duration_s]``.
        duration_s: Duration of the motion [s].
        max_speed_mps: Speed bound of the motion [m/s].
        step_m: Travel allowed between two checks [m].

    Returns:
        Whether every checked position is free (exact, uncached test).
    """
    n = max(1, math.ceil(duration_s / check_period_s(step_m, max_speed_mps) - 1e-9))
    for k in range(n + 1):
        x, y, z = (float(v) for v in position_at(duration_s * k / n))
        if not (world.in_center_region(x, y, z) and world.distance_m(x, y, z) > 0.0):
            return False
    return True
