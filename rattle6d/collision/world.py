"""CollisionWorld: Coal broadphase of obstacles, keep-outs and keep-in walls, queried by the robot.

A state is free when the robot volume lies inside the keep-in union and
touches no keep-out box or obstacle. The keep-in union enters as the boxes of
its complement (:func:`~rattle6d.collision.keep_in.keep_in_complement`) built on
the region the robot's centre may visit, padded by the robot's reach, so one
signed-distance query against one broadphase manager answers all three tests.

Queries:

* :meth:`CollisionWorld.is_free` - the planner's validity test (free by more
  than a margin), with a cache of free balls: the signed distance ``d`` at a
  point is 1-Lipschitz in the translation, so every position within
  ``d - margin`` of a checked point is free by more than ``margin`` (the cache
  only ever answers "free" where the exact test would).
* :meth:`CollisionWorld.distance_m` - signed distance of the planning volume.
* :meth:`CollisionWorld.clearance` - signed distance and nearest points, of the
  planning volume or of the exact parts at a given attitude (local planner
  constraints).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import coal
import numpy as np

from rattle6d.collision.keep_in import keep_in_complement
from rattle6d.collision.robot_volume import CollisionPartLike, RobotVolume
from rattle6d.collision.shapes import box_object, obstacle_object
from rattle6d.world.geometry import AlignedBox, Obstacle, World

_FAR_M = 1e6
_N_BALLS = 3
_CELL_M = 0.02


@dataclass(frozen=True)
class Clearance:
    """Result of a clearance query.

    Attributes:
        distance_m: Signed distance robot - nearest forbidden region [m]
            (negative: penetration).
        point_robot_m: Nearest point on the robot, world frame [m].
        point_world_m: Nearest point on the obstacle / zone boundary, world frame [m].
    """

    distance_m: float
    point_robot_m: tuple[float, float, float]
    point_world_m: tuple[float, float, float]


class CollisionWorld:
    """Obstacles, keep-out boxes and keep-in walls in one Coal broadphase manager.

    Args:
        world: Scenario world (keep-in, keep-out, obstacles).
        volume: Robot volume moved by the planner (see
            :func:`~rattle6d.collision.robot_volume.robot_volume`).
        center_region: Box the robot's centre (CM0) must stay in (planner bounds).
        parts: Exact collision parts (body frame) for attitude-aware clearance.
    """

    def __init__(
        self,
        world: World,
        volume: RobotVolume,
        center_region: AlignedBox,
        parts: Sequence[CollisionPartLike] = (),
    ) -> None:
        self.world = world
        self.volume = volume
        self.center_region = center_region
        self.parts = tuple(parts)
        pad = volume.reach_m + 0.05
        self.wall_region = AlignedBox(
            tuple(a - pad for a in center_region.min_m),  # type: ignore
            tuple(b + pad for b in center_region.max_m),
        )
        self.walls = tuple(keep_in_complement(world.keep_in, self.wall_region))
        self._objects = [box_object(b) for b in self.walls]
        self._objects += [box_object(b) for b in world.keep_out]
        self._objects += [obstacle_object(o) for o in world.obstacles]
        self._manager = coal.DynamicAABBTreeCollisionManager()
        for obj in self._objects:
            self._manager.registerObject(obj)
        self._manager.setup()
        boxes = [o.getAABB() for o in self._objects]
        self._aabb_lo = np.array([np.asarray(b.min_) for b in boxes]).reshape(-1, 3)
        self._aabb_hi = np.array([np.asarray(b.max_) for b in boxes]).reshape(-1, 3)
        self._robot = coal.CollisionObject(volume.shape, coal.Transform3s())
        self._T = coal.Transform3s()
        self._p = np.zeros(3)
        self._cb = coal.DistanceCallBackDefault()
        self._cb.data.request.enable_signed_distance = True
        self._lo = tuple(a - 1e-9 for a in center_region.min_m)
        self._hi = tuple(b + 1e-9 for b in center_region.max_m)
        self._off = volume.offset_world_m
        self._balls: list[tuple[float, float, float, float]] = []
        self._cells: dict[tuple[int, int, int], tuple[float, float, float, float]] = {}
        self._inv_cell = 1.0 / _CELL_M
        self.distance_queries = 0

    # -- construction ---------------------------------------------------------------------
    def with_obstacles(self, extra: Sequence[Obstacle]) -> CollisionWorld:
        """A new world with ``extra`` obstacles added (same robot volume and region)."""
        world = World(
            keep_in=self.world.keep_in,
            keep_out=self.world.keep_out,
            obstacles=self.world.obstacles + tuple(extra),
            random=self.world.random,
            zone_files=self.world.zone_files,
        )
        return CollisionWorld(world, self.volume, self.center_region, self.parts)

    def with_volume(self, volume: RobotVolume) -> CollisionWorld:
        """A new world with another robot volume (e.g. another margin)."""
        return CollisionWorld(self.world, volume, self.center_region, self.parts)

    # -- queries ----------------------------------------------------------------------------
    def in_center_region(self, x: float, y: float, z: float) -> bool:
        """Whether a CM0 position lies in the region the robot may visit."""
        lo, hi = self._lo, self._hi
        return lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1] and lo[2] <= z <= hi[2]

    def distance_m(self, x: float, y: float, z: float) -> float:
        """Signed distance of the planning volume with CM0 at ``(x, y, z)`` [m]."""
        self.distance_queries += 1
        p, off = self._p, self._off
        p[0] = x + off[0]
        p[1] = y + off[1]
        p[2] = z + off[2]
        self._T.setTranslation(p)
        self._robot.setTransform(self._T)
        self._robot.computeAABB()
        cb = self._cb
        cb.data.result.clear()
        cb.data.result.min_distance = _FAR_M
        cb.data.done = False
        self._manager.distance(self._robot, cb)
        return min(float(cb.data.result.min_distance), _FAR_M)

    def is_free(self, x: float, y: float, z: float = 0.0, margin_m: float = 0.0) -> bool:
        """Whether the planning volume with CM0 at ``(x, y, z)`` is free by more than ``margin_m``.

        Cached but exact: a ball of radius ``D`` around a checked point whose
        signed distance was ``D`` is free, so ``|p - c| + margin_m < D`` proves
        ``distance(p) > margin_m`` without a Coal query. Balls are kept for the
        last few queries and per cell of a hash grid.
        """
        lo, hi = self._lo, self._hi
        if not (lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1] and lo[2] <= z <= hi[2]):
            return False
        for bx, by, bz, big_d in self._balls:
            r = big_d - margin_m
            if r > 0.0:
                dx, dy, dz = x - bx, y - by, z - bz
                if dx * dx + dy * dy + dz * dz < r * r:
                    return True
        inv = self._inv_cell
        key = (math.floor(x * inv), math.floor(y * inv), math.floor(z * inv))
        ball = self._cells.get(key)
        if ball is not None:
            bx, by, bz, big_d = ball
            r = big_d - margin_m
            if r > 0.0:
                dx, dy, dz = x - bx, y - by, z - bz
                if dx * dx + dy * dy + dz * dz < r * r:
                    return True
        d = self.distance_m(x, y, z)
        if d <= margin_m:
            return False
        ball = (x, y, z, d - 1e-6)
        balls = self._balls
        balls.insert(0, ball)
        if len(balls) > _N_BALLS:
            balls.pop()
        old = self._cells.get(key)
        if old is None or old[3] < ball[3]:
            self._cells[key] = ball
        return True

    def clear_cache(self) -> None:
        """Forget the cached free balls."""
        self._balls.clear()
        self._cells.clear()

    def clearance(
        self, position_m: Sequence[float], rotation_world_body: np.ndarray | None = None
    ) -> Clearance:
        """Signed distance and nearest points of the robot at a pose.

        Args:
            position_m: CM0 position in the world [m].
            rotation_world_body: Attitude; ``None`` queries the planning volume, a
                rotation queries every exact part at that attitude (needs ``parts``).

        Returns:
            The smallest signed distance and its nearest points.
        """
        p = np.asarray(position_m, dtype=float)
        if rotation_world_body is None:
            shapes = [(self.volume.shape, np.eye(3), p + np.asarray(self._off))]
        else:
            if not self.parts:
                raise ValueError("clearance at an attitude needs the robot's collision parts")
            R = np.asarray(rotation_world_body, dtype=float)
            shapes = [
                (
                    part.geometry,
                    R @ part.placement_in_body[:3, :3],
                    p + R @ part.placement_in_body[:3, 3],
                )
                for part in self.parts
            ]
        best: Clearance | None = None
        req = coal.DistanceRequest()
        req.enable_signed_distance = True
        for geometry, rot, trans in shapes:
            pose = coal.Transform3s(rot, trans)
            obj = coal.CollisionObject(geometry, pose)
            obj.computeAABB()
            # Broadphase lower bound, then exact pairs among the objects whose AABB
            # is within it (nearest points are ordered robot -> world only pairwise).
            cb = coal.DistanceCallBackDefault()
            cb.data.request.enable_signed_distance = True
            cb.data.result.min_distance = _FAR_M
            self._manager.distance(obj, cb)
            d_min = min(float(cb.data.result.min_distance), _FAR_M)
            if d_min >= _FAR_M:
                if best is None:
                    p1 = tuple(trans.tolist())
                    best = Clearance(_FAR_M, p1, p1)  # type: ignore[arg-type]
                continue
            aabb = obj.getAABB()
            lo, hi = np.asarray(aabb.min_), np.asarray(aabb.max_)
            gap = np.maximum(np.maximum(self._aabb_lo - hi, lo - self._aabb_hi), 0.0)
            near = np.flatnonzero(np.linalg.norm(gap, axis=1) <= max(d_min, 0.0) + 1e-6)
            for i in near:
                other = self._objects[int(i)]
                res = coal.DistanceResult()
                d = coal.distance(
                    geometry, pose, other.collisionGeometry(), other.getTransform(), req, res
                )
                if best is None or d < best.distance_m:
                    best = Clearance(
                        float(d),
                        tuple(np.asarray(res.getNearestPoint1()).tolist()),
                        tuple(np.asarray(res.getNearestPoint2()).tolist()),
                    )
        assert best is not None
        return best

    def parts_distance_m(
        self, position_m: Sequence[float], rotation_world_body: np.ndarray
    ) -> float:
        """Signed distance of the exact parts at a pose [m] (:meth:`clearance` without points)."""
        p = np.asarray(position_m, dtype=float)
        R = np.asarray(rotation_world_body, dtype=float)
        cb = coal.DistanceCallBackDefault()
        cb.data.request.enable_signed_distance = True
        best = _FAR_M
        for part in self.parts:
            pose = coal.Transform3s(
                R @ part.placement_in_body[:3, :3], p + R @ part.placement_in_body[:3, 3]
            )
            obj = coal.CollisionObject(part.geometry, pose)
            obj.computeAABB()
            cb.data.result.clear()
            cb.data.result.min_distance = _FAR_M
            cb.data.done = False
            self._manager.distance(obj, cb)
            best = min(best, float(cb.data.result.min_distance))
        return best

    @property
    def object_count(self) -> int:
        """Number of Coal objects in the broadphase (walls + keep-outs + obstacles)."""
        return len(self._objects)

    def __repr__(self) -> str:
        return (
            f"CollisionWorld({len(self.walls)} keep-in walls, {len(self.world.keep_out)} "
            f"keep-outs, {len(self.world.obstacles)} obstacles, volume "
            f"{type(self.volume.shape).__name__} ({self.volume.policy}))"
        )


def position_is_free_exact(
    world: CollisionWorld, position_m: Sequence[float], margin_m: float = 0.0
) -> bool:
    """Uncached validity test (for re-validation and tests): free by more than ``margin_m``."""
    x, y, z = (float(v) for v in position_m)
    return world.in_center_region(x, y, z) and world.distance_m(x, y, z) > margin_m
