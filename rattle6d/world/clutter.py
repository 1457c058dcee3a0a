"""Seeded clutter generation (the paper's n = 50 Monte Carlo obstacle worlds)."""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import ndimage

from rattle6d.world.geometry import BoxObstacle, CylinderObstacle, Obstacle, RandomObstacles, Vec3

#: Height of generated obstacles (vertical prisms through the table plane) [m].
OBSTACLE_HEIGHT_M = 2.0
#: Resolution of the density estimate grid [m].
_GRID_M = 0.02
#: Worlds drawn at most before giving up on the corridor condition.
_MAX_WORLDS = 200


def generate_obstacles(spec: RandomObstacles, start_m: Vec3, goal_m: Vec3) -> tuple[Obstacle, ...]:
    r"""Drop obstacles until their robot-grown footprint covers ``spec.density`` of the region.

    The density is the covered fraction of the region's xy area by the obstacles
    grown by ``spec.robot_radius_m`` (the configuration-space density seen by the
    robot's centre), estimated on a 2 cm grid. A candidate whose grown footprint
    comes within ``spec.endpoint_clearance_m`` of the start or the goal is redrawn.
    A world is kept only if a corridor joins start and goal for a disk of radius
    ``robot_radius_m + path_clearance_m`` (flood fill, 4-connected 2 cm cells,
    region border included); otherwise the next world of the same random stream
    is drawn, so worlds stay deterministic per seed.

    Args:
        spec: Generator settings (seed, density, region, sizes, shapes).
        start_m: Start position (kept free) [m].
        goal_m: Goal position (kept free) [m].

    Returns:
        The obstacles, in drawing order (deterministic for a given spec).
    """
    rng = np.random.default_rng(spec.seed)
    lo, hi = np.asarray(spec.region_min_m[:2]), np.asarray(spec.region_max_m[:2])
    xs = np.arange(lo[0] + _GRID_M / 2, hi[0], _GRID_M)
    ys = np.arange(lo[1] + _GRID_M / 2, hi[1], _GRID_M)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    ends = [np.asarray(start_m[:2], dtype=float), np.asarray(goal_m[:2], dtype=float)]
    end_cells = [
        (
            min(len(xs) - 1, max(0, int((p[0] - lo[0]) / _GRID_M))),
            min(len(ys) - 1, max(0, int((p[1] - lo[1]) / _GRID_M))),
        )
        for p in ends
    ]
    obstacles: tuple[Obstacle, ...] = ()
    for _ in range(_MAX_WORLDS):
        obstacles, corridor_blocked = _draw(spec, rng, gx, gy, ends)
        labels, _ = ndimage.label(~corridor_blocked)
        (i0, j0), (i1, j1) = end_cells
        if labels[i0, j0] != 0 and labels[i0, j0] == labels[i1, j1]:
            break
    return obstacles


def _draw(
    spec: RandomObstacles,
    rng: np.random.Generator,
    gx: np.ndarray,
    gy: np.ndarray,
    keep_free: list[np.ndarray],
) -> tuple[tuple[Obstacle, ...], np.ndarray]:
    """One world: obstacles until the density is reached, and the corridor-test occupancy."""
    lo, hi = np.asarray(spec.region_min_m[:2]), np.asarray(spec.region_max_m[:2])
    covered = np.zeros(gx.shape, dtype=bool)
    wide = np.zeros(gx.shape, dtype=bool)
    grow = spec.robot_radius_m
    grow_wide = grow + spec.path_clearance_m
    obstacles: list[Obstacle] = []
    attempts = 0
    while covered.mean() < spec.density and len(obstacles) < spec.max_obstacles:
        attempts += 1
        if attempts > 100 * spec.max_obstacles:
            break
        center = rng.uniform(lo, hi)
        radius = float(rng.uniform(*spec.radius_range_m))
        shape = spec.shapes[int(rng.integers(len(spec.shapes)))]
        yaw = float(rng.uniform(0.0, np.pi / 2)) if shape == "box" else 0.0
        # Reach of the grown footprint (conservative for boxes: the half diagonal).
        extent = radius * np.sqrt(2) if shape == "box" else radius
        reach = grow + spec.endpoint_clearance_m + extent
        if any(np.linalg.norm(center - p) < reach for p in keep_free):
            continue
        c3 = (float(center[0]), float(center[1]), 0.0)
        name = f"clutter{len(obstacles)}"
        if shape == "box":
            obs: Obstacle = BoxObstacle(
                center_m=c3,
                rpy_rad=(0.0, 0.0, yaw),
                size_m=(2 * radius, 2 * radius, OBSTACLE_HEIGHT_M),
                name=name,
            )
            cy, sy = np.cos(yaw), np.sin(yaw)
            dx, dy = gx - center[0], gy - center[1]
            lx, ly = np.abs(cy * dx + sy * dy), np.abs(-sy * dx + cy * dy)
            ex, ey = np.maximum(lx - radius, 0.0), np.maximum(ly - radius, 0.0)
            dist2 = ex**2 + ey**2
        else:
            obs = CylinderObstacle(
                center_m=c3,
                rpy_rad=(0.0, 0.0, 0.0),
                radius_m=radius,
                length_m=OBSTACLE_HEIGHT_M,
                name=name,
            )
            dist2 = np.maximum(np.hypot(gx - center[0], gy - center[1]) - radius, 0.0) ** 2
        covered |= dist2 <= grow**2
        wide |= dist2 <= grow_wide**2
        obstacles.append(obs)
    # The region's own border blocks the corridor too.
    n = int(np.ceil(grow_wide / _GRID_M))
    wide[:n, :] = wide[-n:, :] = True
    wide[:, :n] = wide[:, -n:] = True
    return tuple(obstacles), wide


def with_random_seed(spec: RandomObstacles, seed: int) -> RandomObstacles:
    """The same generator with another seed."""
    return dataclasses.replace(spec, seed=seed)
