r"""Edge checking: validity along a motion at a resolution tied to speed and robot size.

A motion with acceleration norm at most ``a`` is checked at instants ``h``
apart. Over the interval after (or before) a checked state of speed ``v`` the
speed stays below ``v + a h``, so each point of the interval within ``h / 2`` of
that state lies within

.. math:: r(v) = \tfrac{h}{2} (v + a h)

of it. Every point of an interval is within ``h / 2`` in time of one of its two
end states, so requiring the robot volume to be free by more than ``r(v)`` at
every checked state (:func:`sweep_margin_m`) proves the whole motion free: no
motion can tunnel through a wall, however thin. The margin grows with the
speed; the period is chosen so that the travel between checks at the speed
limit, ``(v_max + a h) h``, is at most a resolution itself bounded by
half the robot's smallest half extent (:func:`max_step_m`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from rattle6d.collision.robot_volume import RobotVolume
from rattle6d.collision.world import CollisionWorld


def max_step_m(volume: RobotVolume, edge_resolution_m: float) -> float:
    """Largest travel between two checked states [m]: the resolution, tied to robot size."""
    return min(edge_resolution_m, 0.5 * min(volume.half_extent_m))


def check_period_s(step_m: float, max_speed_mps: float, max_accel_mps2: float) -> float:
    """Period ``h`` with ``(v_max + a h) h = step_m`` [s]."""
    v, a = max_speed_mps, max_accel_mps2
    if a <= 0.0:
        return step_m / v
    return (-v + math.sqrt(v * v + 4.0 * a * step_m)) / (2.0 * a)


def sweep_margin_m(speed_mps: float, max_accel_mps2: float, period_s: float) -> float:
    """Clearance a checked state of speed ``speed_mps`` needs to cover its half intervals [m]."""
    return 0.5 * period_s * (speed_mps + max_accel_mps2 * period_s)


def is_motion_free(
    world: CollisionWorld,
    state_at: Callable[[float], tuple[Sequence[float], float]],
    duration_s: float,
    period_s: float,
    max_accel_mps2: float,
) -> bool:
    """Exact (uncached) check of a motion at a period of at most ``period_s``.

    Args:
        world: Collision world.
        state_at: ``t -> (CM0 position (x, y, z), speed)`` for ``t`` in ``[0, duration_s]``.
        duration_s: Duration of the motion [s].
        period_s: Largest time between checks [s].
        max_accel_mps2: Bound on the acceleration norm along the motion [m/s^2].

    Returns:
        Whether every checked state is free by its sweep margin (then the whole
        motion is free).
    """
    n = max(1, math.ceil(duration_s / period_s - 1e-9))
    h = duration_s / n
    for k in range(n + 1):
        (x, y, z), speed = state_at(duration_s * k / n)
        margin = sweep_margin_m(speed, max_accel_mps2, h)
        if not (world.in_center_region(x, y, z) and world.distance_m(x, y, z) > margin):
            return False
    return True
