"""World description of a scenario: keep-in / keep-out boxes and obstacles (ISS or table frame).

All positions are in the world frame [m] (ISS frame for ``iss`` scenarios, the
table frame with z up for ``granite``). Rotations are roll-pitch-yaw [rad]
(``R = Rz(yaw) Ry(pitch) Rx(roll)``). The point tests here are analytic and
vectorised; the collision checks with the robot's volume live in
:mod:`rattle6d.collision`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

Vec3 = tuple[float, float, float]


def rotation_from_rpy(rpy_rad: Vec3) -> np.ndarray:
    """Rotation matrix ``Rz(yaw) Ry(pitch) Rx(roll)`` of roll-pitch-yaw angles [rad]."""
    r, p, y = rpy_rad
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


@dataclass(frozen=True)
class AlignedBox:
    """Axis-aligned box of the world frame (keep-in or keep-out zone).

    Attributes:
        min_m: Lower corner [m].
        max_m: Upper corner [m] (strictly above ``min_m`` on every axis).
    """

    min_m: Vec3
    max_m: Vec3

    @classmethod
    def from_corners(cls, a: Vec3, b: Vec3) -> AlignedBox:
        """Box spanned by two opposite corners given in any order (NASA zone files)."""
        return cls(
            tuple(min(x, y) for x, y in zip(a, b, strict=True)),  # type: ignore[arg-type]
            tuple(max(x, y) for x, y in zip(a, b, strict=True)),
        )

    def contains(self, points_m: np.ndarray) -> np.ndarray:
        """Whether each point (rows of an ``(n, 3)`` array) lies in the closed box."""
        p = np.atleast_2d(points_m)
        return np.all((p >= np.asarray(self.min_m)) & (p <= np.asarray(self.max_m)), axis=1)

    @property
    def size_m(self) -> Vec3:
        """Side lengths [m]."""
        return tuple(b - a for a, b in zip(self.min_m, self.max_m, strict=True))  # type: ignore

    @property
    def center_m(self) -> Vec3:
        """Centre [m]."""
        return tuple(0.5 * (a + b) for a, b in zip(self.min_m, self.max_m, strict=True))  # type: ignore


@dataclass(frozen=True)
class _PosedShape:
    center_m: Vec3
    rpy_rad: Vec3

    def _local(self, points_m: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(np.asarray(points_m, dtype=float)) - np.asarray(self.center_m)
        return p @ rotation_from_rpy(self.rpy_rad)

    @property
    def rotation(self) -> np.ndarray:
        """Rotation matrix of the shape frame in the world."""
        return rotation_from_rpy(self.rpy_rad)


@dataclass(frozen=True)
class BoxObstacle(_PosedShape):
    """Box obstacle.

    Attributes:
        center_m: Centre [m].
        rpy_rad: Orientation (roll, pitch, yaw) [rad].
        size_m: Full side lengths along its own axes [m].
        name: Label used in reports.
    """

    size_m: Vec3 = (0.1, 0.1, 0.1)
    name: str = ""

    def contains(self, points_m: np.ndarray) -> np.ndarray:
        """Whether each point lies inside the (closed) box."""
        return np.all(np.abs(self._local(points_m)) <= 0.5 * np.asarray(self.size_m), axis=1)

    def area_xy_m2(self) -> float:
        """Footprint area in the xy plane (for axis-aligned-in-z boxes)."""
        return self.size_m[0] * self.size_m[1]


@dataclass(frozen=True)
class SphereObstacle(_PosedShape):
    """Sphere obstacle.

    Attributes:
        center_m: Centre [m].
        rpy_rad: Unused (kept for a uniform interface).
        radius_m: Radius [m].
        name: Label used in reports.
    """

    radius_m: float = 0.1
    name: str = ""

    def contains(self, points_m: np.ndarray) -> np.ndarray:
        """Whether each point lies inside the (closed) sphere."""
        return np.sum(self._local(points_m) ** 2, axis=1) <= self.radius_m**2


@dataclass(frozen=True)
class EllipsoidObstacle(_PosedShape):
    """Ellipsoid obstacle (the authors' obstacle type).

    Attributes:
        center_m: Centre [m].
        rpy_rad: Orientation (roll, pitch, yaw) [rad].
        radii_m: Semi-axes along its own axes [m].
        name: Label used in reports.
    """

    radii_m: Vec3 = (0.1, 0.1, 0.1)
    name: str = ""

    def contains(self, points_m: np.ndarray) -> np.ndarray:
        """Whether each point lies inside the (closed) ellipsoid."""
        return np.sum((self._local(points_m) / np.asarray(self.radii_m)) ** 2, axis=1) <= 1.0


@dataclass(frozen=True)
class CylinderObstacle(_PosedShape):
    """Cylinder obstacle, axis along its own z (vertical unless rotated).

    Attributes:
        center_m: Centre [m].
        rpy_rad: Orientation (roll, pitch, yaw) [rad].
        radius_m: Radius [m].
        length_m: Length along the axis [m].
        name: Label used in reports.
    """

    radius_m: float = 0.1
    length_m: float = 2.0
    name: str = ""

    def contains(self, points_m: np.ndarray) -> np.ndarray:
        """Whether each point lies inside the (closed) cylinder."""
        q = self._local(points_m)
        return (q[:, 0] ** 2 + q[:, 1] ** 2 <= self.radius_m**2) & (
            np.abs(q[:, 2]) <= 0.5 * self.length_m
        )


Obstacle = BoxObstacle | SphereObstacle | EllipsoidObstacle | CylinderObstacle

#: Obstacle ``type`` names of the scenario files.
OBSTACLE_TYPES: dict[str, type] = {
    "box": BoxObstacle,
    "sphere": SphereObstacle,
    "ellipsoid": EllipsoidObstacle,
    "cylinder": CylinderObstacle,
}


@dataclass(frozen=True)
class RandomObstacles:
    """Seeded generator of clutter (the paper's Monte Carlo world).

    Obstacles (vertical cylinders and boxes) are dropped uniformly in the region
    until the area covered by them, *grown by* ``robot_radius_m``, reaches
    ``density`` of the region: the density is measured in the robot centre's
    configuration space, as for the paper's obstacles "inflated for Astrobee
    radius". Obstacles that would cover the start or goal (with
    ``endpoint_clearance_m``) are redrawn.

    Attributes:
        seed: Seed of the generator (NumPy PCG64).
        density: Target covered fraction of the region, in (0, 0.9].
        region_min_m: Lower corner of the region [m] (xy used in granite).
        region_max_m: Upper corner of the region [m].
        radius_range_m: Obstacle radius range (half side for boxes) [m].
        shapes: Shapes to draw from (``cylinder``, ``box``).
        robot_radius_m: Growth used to measure density [m].
        endpoint_clearance_m: Extra free distance kept around start and goal [m].
        path_clearance_m: Extra width of the corridor that must join start and goal
            (for a disk of radius ``robot_radius_m + path_clearance_m``) [m].
        max_obstacles: Safety cap on the count.
    """

    seed: int = 0
    density: float = 0.3
    region_min_m: Vec3 = (-1.0, -1.0, -1.0)
    region_max_m: Vec3 = (1.0, 1.0, 1.0)
    radius_range_m: tuple[float, float] = (0.05, 0.15)
    shapes: tuple[str, ...] = ("cylinder", "box")
    robot_radius_m: float = 0.25
    endpoint_clearance_m: float = 0.05
    path_clearance_m: float = 0.05
    max_obstacles: int = 200


@dataclass(frozen=True)
class World:
    """Everything the robot must stay inside of or away from.

    Attributes:
        keep_in: Boxes whose union the robot must stay inside.
        keep_out: Boxes the robot must not touch.
        obstacles: Obstacles the robot must not touch (incl. generated ones).
        random: Generator of the random obstacles, if the scenario has one.
        zone_files: Zone files imported (for reports).
    """

    keep_in: tuple[AlignedBox, ...]
    keep_out: tuple[AlignedBox, ...] = ()
    obstacles: tuple[Obstacle, ...] = ()
    random: RandomObstacles | None = None
    zone_files: tuple[str, ...] = ()

    def point_in_keep_in(self, point_m: Vec3) -> bool:
        """Whether a point lies in the union of the keep-in boxes."""
        return any(bool(b.contains(np.asarray(point_m))[0]) for b in self.keep_in)

    def point_blocked_by(self, point_m: Vec3) -> str | None:
        """Name of a keep-out box or obstacle containing the point, or ``None``."""
        p = np.asarray(point_m, dtype=float)
        for i, box in enumerate(self.keep_out):
            if box.contains(p)[0]:
                return f"keep_out[{i}]"
        for i, obs in enumerate(self.obstacles):
            if obs.contains(p)[0]:
                return f"obstacles[{i}]" + (f" ({obs.name})" if obs.name else "")
        return None

    def keep_in_bounds(self) -> AlignedBox:
        """Bounding box of the keep-in union."""
        lo = np.min([b.min_m for b in self.keep_in], axis=0)
        hi = np.max([b.max_m for b in self.keep_in], axis=0)
        return AlignedBox(tuple(lo.tolist()), tuple(hi.tolist()))
