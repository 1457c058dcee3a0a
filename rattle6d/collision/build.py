"""Build the collision world of a scenario (for the global planner and the local planner)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rattle6d.collision.robot_volume import CollisionPartLike, robot_volume
from rattle6d.collision.world import CollisionWorld
from rattle6d.model.mode import mode_spec
from rattle6d.scenario.settings import AttitudePolicy, PlannerSettings
from rattle6d.world.geometry import AlignedBox, World


def center_region(
    world: World, settings: PlannerSettings, mode: str, z_plane_m: float = 0.0
) -> AlignedBox:
    """Box CM0 may visit: the planner bounds, else the keep-in bounds (granite: z fixed)."""
    if settings.bounds_min_m is not None and settings.bounds_max_m is not None:
        lo, hi = list(settings.bounds_min_m), list(settings.bounds_max_m)
    else:
        b = world.keep_in_bounds()
        lo, hi = list(b.min_m), list(b.max_m)
    if mode_spec(mode).planar:
        lo[2] = hi[2] = z_plane_m
    return AlignedBox(tuple(lo), tuple(hi))  # type: ignore[arg-type]


def build_collision_world(
    world: World,
    parts: Sequence[CollisionPartLike],
    mode: str,
    settings: PlannerSettings,
    *,
    margin_m: float | None = None,
    policy: AttitudePolicy | None = None,
    rotation_world_body: np.ndarray | None = None,
    z_plane_m: float = 0.0,
) -> CollisionWorld:
    """Collision world of a scenario's world and robot.

    Args:
        world: Scenario world.
        parts: Robot collision parts (body frame, CM0).
        mode: ``granite`` or ``iss``.
        settings: Planner settings (bounds, margin, attitude policy defaults).
        margin_m: Inflation of the robot volume (default: ``settings.inflation_margin_m``).
        policy: Attitude policy of the volume (default: ``settings.attitude_policy``).
        rotation_world_body: Attitude held by the ``fixed`` policy.
        z_plane_m: Height of CM0 in granite mode [m].

    Returns:
        The world; :meth:`CollisionWorld.clearance` with a rotation queries the exact parts.
    """
    vol = robot_volume(
        parts,
        mode,  # type: ignore[arg-type]
        settings.attitude_policy if policy is None else policy,
        settings.inflation_margin_m if margin_m is None else margin_m,
        rotation_world_body,
    )
    return CollisionWorld(world, vol, center_region(world, settings, mode, z_plane_m), parts)
