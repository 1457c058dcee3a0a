"""Build the collision world of a world description and a robot volume."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np

from rattle6d.collision.robot_volume import CollisionPartLike, robot_volume
from rattle6d.collision.world import CollisionWorld
from rattle6d.model.mode import ModeSpec, mode_spec
from rattle6d.world.geometry import AlignedBox, Vec3, World

AttitudePolicy = Literal["fixed", "any"]


def center_region(
    world: World,
    bounds_min_m: Vec3 | None,
    bounds_max_m: Vec3 | None,
    mode: ModeSpec | str,
    z_plane_m: float = 0.0,
) -> AlignedBox:
    """Box CM0 may visit: the given bounds, else the keep-in bounds (granite: z fixed)."""
    if bounds_min_m is not None and bounds_max_m is not None:
        lo, hi = list(bounds_min_m), list(bounds_max_m)
    else:
        b = world.keep_in_bounds()
        lo, hi = list(b.min_m), list(b.max_m)
    if mode_spec(mode).planar:
        lo[2] = hi[2] = z_plane_m
    return AlignedBox(tuple(lo), tuple(hi))  # type: ignore[arg-type]


def build_collision_world(
    world: World,
    parts: Sequence[CollisionPartLike],
    mode: ModeSpec | str,
    *,
    margin_m: float,
    policy: AttitudePolicy,
    bounds_min_m: Vec3 | None = None,
    bounds_max_m: Vec3 | None = None,
    rotation_world_body: np.ndarray | None = None,
    z_plane_m: float = 0.0,
) -> CollisionWorld:
    """Collision world of a world and a robot.

    Args:
        world: World description.
        parts: Robot collision parts (body frame, CM0).
        mode: The mode.
        margin_m: Inflation of the robot volume [m].
        policy: Attitude policy of the volume (``fixed`` or ``any``).
        bounds_min_m: Lower corner of the box CM0 may visit (default: keep-in bounds).
        bounds_max_m: Upper corner of that box.
        rotation_world_body: Attitude held by the ``fixed`` policy.
        z_plane_m: Height of CM0 in granite mode [m].

    Returns:
        The world; :meth:`CollisionWorld.clearance` with a rotation queries the exact parts.
    """
    vol = robot_volume(parts, mode, policy, margin_m, rotation_world_body)
    region = center_region(world, bounds_min_m, bounds_max_m, mode, z_plane_m)
    return CollisionWorld(world, vol, region, parts)
