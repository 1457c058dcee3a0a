"""The robot (+ grasped payload) as Coal shapes, and the single bounding volume the planner moves.

Parts come from :mod:`rattle6d.model.robot` (``robot.collision_parts``) or any
objects with ``name``, ``geometry`` (a Coal shape) and ``placement_in_body``
(4x4 transform in the body frame at CM0).

The global planner plans translation only, so it checks one conservative
volume around the parts:

* ``fixed`` attitude policy: the world-axis-aligned bounding box of the parts at
  the held attitude (exact for parts that are boxes aligned with the world);
* ``any`` attitude policy: a volume invariant under every rotation the mode
  allows - a CM0-centred sphere (ISS) or a vertical cylinder about CM0 (granite,
  rotation about z only).

Both are inflated by a margin. Every part is bounded by the vertices of a
polytope containing it (box corners; a circumscribed 32-gon prism for
cylinders; the bounding box for other shapes), so the volume always holds the
robot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, Protocol

import coal
import numpy as np

from rattle6d.model.mode import mode_spec

_N_RIM = 32


class CollisionPartLike(Protocol):
    """What the collision layer needs of a robot collision part."""

    name: str
    geometry: coal.CollisionGeometry
    placement_in_body: np.ndarray


def part_hull_points(part: CollisionPartLike) -> np.ndarray:
    """Vertices of a polytope holding the part, in the body frame, shape ``(k, 3)``."""
    g = part.geometry
    if isinstance(g, coal.Box):
        h = np.asarray(g.halfSide, dtype=float)
        local = np.array(
            [
                [sx * h[0], sy * h[1], sz * h[2]]
                for sx in (-1, 1)
                for sy in (-1, 1)
                for sz in (-1, 1)
            ]
        )
    elif isinstance(g, coal.Cylinder):
        r = g.radius / math.cos(math.pi / _N_RIM)
        a = np.linspace(0.0, 2 * math.pi, _N_RIM, endpoint=False)
        rim = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
        local = np.vstack(
            [np.column_stack([rim, np.full(_N_RIM, z)]) for z in (-g.halfLength, g.halfLength)]
        )
    else:
        g.computeLocalAABB()
        lo, hi = np.asarray(g.aabb_local.min_), np.asarray(g.aabb_local.max_)
        local = np.array(
            [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
    T = np.asarray(part.placement_in_body, dtype=float)
    return local @ T[:3, :3].T + T[:3, 3]


def hull_points(parts: Sequence[CollisionPartLike]) -> np.ndarray:
    """Hull vertices of every part, body frame, shape ``(k, 3)``."""
    return np.vstack([part_hull_points(p) for p in parts])


@dataclass(frozen=True)
class RobotVolume:
    """One Coal shape that holds the robot, placed relative to CM0.

    Attributes:
        shape: ``coal.Box``, ``coal.Sphere`` or ``coal.Cylinder`` (axis z), already inflated.
        offset_world_m: Centre of the shape minus the position of CM0, world axes [m].
        policy: ``fixed`` or ``any`` attitude policy it was built for.
        margin_m: Inflation included in ``shape`` [m].
        half_extent_m: Half extent of the shape along each world axis [m].
    """

    shape: coal.CollisionGeometry
    offset_world_m: tuple[float, float, float]
    policy: str
    margin_m: float
    half_extent_m: tuple[float, float, float]

    @property
    def reach_m(self) -> float:
        """Largest distance from CM0 to any point of the volume [m]."""
        return float(np.linalg.norm(np.abs(self.offset_world_m) + np.asarray(self.half_extent_m)))


def robot_volume(
    parts: Sequence[CollisionPartLike],
    mode: Literal["granite", "iss"],
    policy: Literal["fixed", "any"],
    margin_m: float = 0.0,
    rotation_world_body: np.ndarray | None = None,
) -> RobotVolume:
    """Bounding volume of the robot for translational planning.

    Args:
        parts: Collision parts in the body frame (CM0).
        mode: ``granite`` (rotation about z only) or ``iss``.
        policy: ``fixed`` (attitude held at ``rotation_world_body``) or ``any``.
        margin_m: Inflation added on every side [m].
        rotation_world_body: Held attitude for ``fixed`` (default: identity).

    Returns:
        The volume, inflated by ``margin_m``.
    """
    if not parts:
        raise ValueError("robot_volume needs at least one collision part")
    pts = hull_points(parts)
    if policy == "fixed":
        R = np.eye(3) if rotation_world_body is None else np.asarray(rotation_world_body)
        w = pts @ R.T
        lo, hi = w.min(axis=0) - margin_m, w.max(axis=0) + margin_m
        half = 0.5 * (hi - lo)
        return RobotVolume(
            coal.Box(*(2 * half)), tuple(0.5 * (lo + hi)), "fixed", margin_m, tuple(half)
        )
    if not mode_spec(mode).planar:
        r = float(np.linalg.norm(pts, axis=1).max()) + margin_m
        return RobotVolume(coal.Sphere(r), (0.0, 0.0, 0.0), "any", margin_m, (r, r, r))
    r = float(np.hypot(pts[:, 0], pts[:, 1]).max()) + margin_m
    z_lo, z_hi = float(pts[:, 2].min()) - margin_m, float(pts[:, 2].max()) + margin_m
    half_h = 0.5 * (z_hi - z_lo)
    return RobotVolume(
        coal.Cylinder(r, 2 * half_h),
        (0.0, 0.0, 0.5 * (z_lo + z_hi)),
        "any",
        margin_m,
        (r, r, half_h),
    )
