"""Reference shortest path of the inflated robot volume (benchmark only, not used by the planner).

The planner's CM0 region is gridded (2-D on the granite table, 3-D on the ISS),
the signed distance of the planner's inflated robot volume is queried at every
grid point, and a grid edge exists when the balls of those radii around its two
ends cover it (the distance is 1-Lipschitz in the translation, so the segment is
free). Dijkstra on the 16-connected (2-D) or 26-connected (3-D) grid gives the
homotopy class; the path is then pulled taut with exact segment checks
(conservative advancement along the segment) and its vertices relaxed towards
the chord of their neighbours until nothing shortens it by more than 0.1 mm.

The result is the shortest collision-free path of a point whose free space is
where the inflated volume has positive signed distance, i.e. what a
geometric planner with the same robot volume and margin could reach. It
ignores the dynamics and the planner's speed-dependent sweep margin, so a
plan cannot be shorter (up to the grid's effect on the homotopy).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

_EPS_M = 1e-3


@dataclass(frozen=True)
class ShortestPath:
    """Reference path.

    Attributes:
        length_m: Length of the taut path [m] (nan if none).
        points: Vertices, shape ``(k, dim)``.
        grid_length_m: Length of the grid path before pulling it taut [m].
        queries: Signed-distance queries used.
    """

    length_m: float
    points: np.ndarray
    grid_length_m: float
    queries: int


class _Space:
    def __init__(self, collision, dim: int, z_plane_m: float) -> None:
        self.collision = collision
        self.dim = dim
        self.z = z_plane_m

    def distance(self, p: np.ndarray) -> float:
        x, y = float(p[0]), float(p[1])
        z = self.z if self.dim == 2 else float(p[2])
        if not self.collision.in_center_region(x, y, z):
            return -1.0
        return self.collision.distance_m(x, y, z)

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Exact check: advance by the signed distance (never further) until ``b``."""
        total = float(np.linalg.norm(b - a))
        if total == 0.0:
            return self.distance(a) > 0.0
        u = (b - a) / total
        s = 0.0
        while True:
            d = self.distance(a + s * u)
            if d <= _EPS_M:
                return False
            if s >= total:
                return True
            s = min(total, s + d)


def shortest_path(
    collision, start_m, goal_m, dim: int, z_plane_m: float = 0.0, cell_m: float = 0.01
) -> ShortestPath:
    """Shortest path of the inflated robot volume from ``start_m`` to ``goal_m``.

    Args:
        collision: The planner's :class:`~rattle6d.collision.world.CollisionWorld`.
        start_m: Start CM0 position (``dim`` components used).
        goal_m: Goal CM0 position.
        dim: 2 (granite) or 3 (ISS).
        z_plane_m: CM0 height on the granite table [m].
        cell_m: Grid spacing [m].

    Returns:
        The reference (``length_m`` nan when the grid joins no path).
    """
    space = _Space(collision, dim, z_plane_m)
    q0 = collision.distance_queries
    lo = np.asarray(collision.center_region.min_m[:dim], dtype=float)
    hi = np.asarray(collision.center_region.max_m[:dim], dtype=float)
    shape = tuple(math.floor((h - lw) / cell_m) + 1 for lw, h in zip(lo, hi, strict=True))
    axes = [lo[i] + cell_m * np.arange(shape[i]) for i in range(dim)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)
    dist = np.array([space.distance(p) for p in pts])
    start = np.asarray(start_m[:dim], dtype=float)
    goal = np.asarray(goal_m[:dim], dtype=float)
    n = len(pts)
    idx = np.arange(n).reshape(shape)
    offsets = [
        o
        for o in itertools.product(*[range(-2, 3)] * dim)
        if any(o)
        and max(abs(c) for c in o) <= (2 if dim == 2 else 1)
        and (dim == 3 or math.gcd(*[abs(c) for c in o]) == 1)
    ]
    rows, cols, weights = [], [], []
    for off in offsets:
        src = [slice(max(0, -c), s - max(0, c)) for c, s in zip(off, shape, strict=True)]
        dst = [slice(max(0, c), s - max(0, -c)) for c, s in zip(off, shape, strict=True)]
        a = idx[tuple(src)].ravel()
        b = idx[tuple(dst)].ravel()
        length = cell_m * math.sqrt(sum(c * c for c in off))
        ok = (dist[a] > 0) & (dist[b] > 0) & (dist[a] + dist[b] > length)
        rows.append(a[ok])
        cols.append(b[ok])
        weights.append(np.full(int(ok.sum()), length))
    # start and goal joined to the grid points around them by exact segments
    extra = []
    for k, p in enumerate((start, goal)):
        near = np.flatnonzero(np.linalg.norm(pts - p, axis=1) <= 1.5 * cell_m * math.sqrt(dim))
        for j in near:
            if dist[j] > 0 and space.segment_free(p, pts[j]):
                extra.append((n + k, int(j), float(np.linalg.norm(pts[j] - p))))
    rows.append(np.array([e[0] for e in extra] + [e[1] for e in extra], dtype=int))
    cols.append(np.array([e[1] for e in extra] + [e[0] for e in extra], dtype=int))
    weights.append(np.array([e[2] for e in extra] * 2))
    graph = coo_matrix(
        (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
        shape=(n + 2, n + 2),
    ).tocsr()
    cost, pred = dijkstra(graph, indices=n, return_predecessors=True)
    if not math.isfinite(cost[n + 1]):
        return ShortestPath(math.nan, np.zeros((0, dim)), math.nan, collision.distance_queries - q0)
    chain = [n + 1]
    while chain[-1] != n:
        chain.append(int(pred[chain[-1]]))
    all_pts = np.vstack([pts, start, goal])
    path = all_pts[chain[::-1]]
    grid_length = float(cost[n + 1])
    path = _pull_taut(space, path)
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    return ShortestPath(length, path, grid_length, collision.distance_queries - q0)


def _pull_taut(space: _Space, path: np.ndarray) -> np.ndarray:
    """Greedy line-of-sight pulling, then vertex relaxation towards the neighbours' chord."""
    out = [path[0]]
    i = 0
    while i < len(path) - 1:
        j = i + 1
        while j + 1 < len(path) and space.segment_free(path[i], path[j + 1]):
            j += 1
        out.append(path[j])
        i = j
    pts = [np.asarray(p, dtype=float) for p in out]
    for _ in range(200):
        gain = 0.0
        k = 1
        while k < len(pts) - 1:
            a, p, b = pts[k - 1], pts[k], pts[k + 1]
            if space.segment_free(a, b):
                gain += np.linalg.norm(p - a) + np.linalg.norm(b - p) - np.linalg.norm(b - a)
                del pts[k]
                continue
            # slide p towards the chord a-b: largest free fraction by bisection
            ab = b - a
            foot = a + np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0) * ab
            lo_f, hi_f = 0.0, 1.0
            for _ in range(12):
                mid = 0.5 * (lo_f + hi_f)
                q = p + mid * (foot - p)
                if space.segment_free(a, q) and space.segment_free(q, b):
                    lo_f = mid
                else:
                    hi_f = mid
            if lo_f > 0.0:
                q = p + lo_f * (foot - p)
                gain += (
                    np.linalg.norm(p - a)
                    + np.linalg.norm(b - p)
                    - np.linalg.norm(q - a)
                    - np.linalg.norm(b - q)
                )
                pts[k] = q
            k += 1
        if gain < 1e-4:
            break
    return np.array(pts)
