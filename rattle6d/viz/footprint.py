"""Body poses from logged states and x-y footprints of world and robot shapes (top views).

The footprint of a shape is its orthogonal projection onto the world x-y plane:
exact for spheres and ellipsoids (an ellipse), the convex hull of the corners for
boxes and of the two rims for cylinders (both convex, so the hull is exact up to
the rim sampling).
"""

from __future__ import annotations

import math

import coal
import numpy as np

from rattle6d.model.mode import MODES, mode_spec
from rattle6d.viz._atomic import VizError
from rattle6d.world.geometry import (
    BoxObstacle,
    CylinderObstacle,
    EllipsoidObstacle,
    Obstacle,
    SphereObstacle,
)

_N_ARC = 48


def body_poses(mode: str, x: np.ndarray) -> np.ndarray:
    """Homogeneous poses of the body frame (CM0) in the world.

    Args:
        mode: ``"iss"`` (x = [p, q_xyzw, v, w]) or ``"granite"`` (x = [x, y, yaw, ...]).
        x: States, shape (K, nx) or (nx,).

    Returns:
        Poses, shape (K, 4, 4); granite poses lie at z = 0.
    """
    x = np.atleast_2d(np.asarray(x, dtype=float))
    poses = np.tile(np.eye(4), (x.shape[0], 1, 1))
    if getattr(mode, "name", mode) not in MODES:
        raise VizError(f"mode must be 'iss' or 'granite', got {mode!r}")
    if not mode_spec(mode).planar:
        q = x[:, 3:7] / np.linalg.norm(x[:, 3:7], axis=1, keepdims=True)
        qx, qy, qz, qw = q.T
        poses[:, 0, 0] = 1 - 2 * (qy**2 + qz**2)
        poses[:, 0, 1] = 2 * (qx * qy - qz * qw)
        poses[:, 0, 2] = 2 * (qx * qz + qy * qw)
        poses[:, 1, 0] = 2 * (qx * qy + qz * qw)
        poses[:, 1, 1] = 1 - 2 * (qx**2 + qz**2)
        poses[:, 1, 2] = 2 * (qy * qz - qx * qw)
        poses[:, 2, 0] = 2 * (qx * qz - qy * qw)
        poses[:, 2, 1] = 2 * (qy * qz + qx * qw)
        poses[:, 2, 2] = 1 - 2 * (qx**2 + qy**2)
        poses[:, :3, 3] = x[:, :3]
    else:
        c, s = np.cos(x[:, 2]), np.sin(x[:, 2])
        poses[:, 0, 0], poses[:, 0, 1], poses[:, 1, 0], poses[:, 1, 1] = c, -s, s, c
        poses[:, :2, 3] = x[:, :2]
    return poses


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points (Andrew's monotone chain), counter-clockwise, shape (h, 2)."""
    pts = sorted(set(map(tuple, np.round(np.asarray(points, dtype=float)[:, :2], 12))))
    if len(pts) <= 2:
        return np.array(pts, dtype=float).reshape(-1, 2)

    def cross(o, a, b) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    upper: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def _box_corners(half: np.ndarray) -> np.ndarray:
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return signs * np.asarray(half, dtype=float)


def _rims(radius: float, half_length: float) -> np.ndarray:
    a = np.linspace(0.0, 2 * math.pi, _N_ARC, endpoint=False)
    ring = np.column_stack([radius * np.cos(a), radius * np.sin(a)])
    return np.vstack(
        [np.column_stack([ring, np.full(_N_ARC, z)]) for z in (-half_length, half_length)]
    )


def _ellipse_xy(center: np.ndarray, rotation: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Projection onto x-y of the ellipsoid ``{R diag(r) u + c : |u| <= 1}``."""
    sigma = rotation @ np.diag(np.asarray(radii, dtype=float) ** 2) @ rotation.T
    chol = np.linalg.cholesky(sigma[:2, :2])
    a = np.linspace(0.0, 2 * math.pi, _N_ARC, endpoint=False)
    return center[:2] + np.column_stack([np.cos(a), np.sin(a)]) @ chol.T


def _transform(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    return points @ pose[:3, :3].T + pose[:3, 3]


def obstacle_footprint_xy(obs: Obstacle) -> np.ndarray:
    """x-y footprint polygon of a world obstacle, shape (n, 2) [m]."""
    c = np.asarray(obs.center_m, dtype=float)
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = obs.rotation, c
    if isinstance(obs, BoxObstacle):
        return convex_hull_2d(_transform(_box_corners(0.5 * np.asarray(obs.size_m)), pose))
    if isinstance(obs, SphereObstacle):
        return _ellipse_xy(c, np.eye(3), np.full(3, obs.radius_m))
    if isinstance(obs, EllipsoidObstacle):
        return _ellipse_xy(c, obs.rotation, np.asarray(obs.radii_m))
    if isinstance(obs, CylinderObstacle):
        return convex_hull_2d(_transform(_rims(obs.radius_m, 0.5 * obs.length_m), pose))
    raise VizError(f"unknown obstacle type {type(obs).__name__}")


def shape_points_local(geometry: coal.CollisionGeometry) -> np.ndarray:
    """Boundary points of a coal primitive in its own frame, shape (n, 3) [m].

    Boxes give their corners, cylinders their rims (axis z), spheres and
    ellipsoids a sampled surface; other shapes fall back to their local AABB.
    """
    if isinstance(geometry, coal.Box):
        return _box_corners(np.asarray(geometry.halfSide))
    if isinstance(geometry, coal.Cylinder):
        return _rims(geometry.radius, geometry.halfLength)
    if isinstance(geometry, (coal.Sphere, coal.Ellipsoid)):
        radii = (
            np.full(3, geometry.radius)
            if isinstance(geometry, coal.Sphere)
            else np.asarray(geometry.radii)
        )
        u = np.linspace(0, math.pi, 13)
        v = np.linspace(0, 2 * math.pi, _N_ARC, endpoint=False)
        uu, vv = np.meshgrid(u, v)
        unit = np.column_stack(
            [
                (np.sin(uu) * np.cos(vv)).ravel(),
                (np.sin(uu) * np.sin(vv)).ravel(),
                np.cos(uu).ravel(),
            ]
        )
        return unit * radii
    geometry.computeLocalAABB()
    box = geometry.aabb_local
    lo, hi = np.asarray(box.min_), np.asarray(box.max_)
    return 0.5 * (lo + hi) + _box_corners(0.5 * (hi - lo))


def payload_part_names(robot) -> frozenset[str]:
    """Names of the collision parts that belong to the grasped payload (if any)."""
    spec = robot.spec
    if spec.payload is None:
        return frozenset()
    stem = spec.attachments[spec.payload].stem
    return frozenset(p.name for p in robot.collision_parts if p.name.startswith(stem))


def robot_footprints_xy(robot, pose_world_body: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """x-y footprint polygon of each collision part with the body at a pose.

    Args:
        robot: A :class:`~rattle6d.model.robot.Robot` (its ``collision_parts``).
        pose_world_body: 4x4 pose of the body frame (CM0) in the world.

    Returns:
        ``(part name, polygon (n, 2))`` per part [m].
    """
    out = []
    for part in robot.collision_parts:
        pose = pose_world_body @ part.placement_in_body
        out.append((part.name, convex_hull_2d(_transform(shape_points_local(part.geometry), pose))))
    return out
