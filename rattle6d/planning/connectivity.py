r"""Proof that a start is cut off from a goal: flood fill over an optimistic occupancy grid.

A grid cell is *passable* when the signed distance ``d`` of the robot volume at
its centre exceeds minus the cell's half diagonal ``h``. ``d`` is 1-Lipschitz in
the translation, so a cell holding any free position has ``d(centre) > -h``:
every free position lies in a passable cell, and a continuous free path visits
a chain of cells that touch by a face, an edge or a corner. If no such chain of
passable cells joins the start's cell to the goal's cell, no collision-free
path exists at all (whatever the dynamics), and the planner can say so.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Sequence

import numpy as np

from rattle6d.collision.world import CollisionWorld


def provably_disconnected(
    world: CollisionWorld,
    start_m: Sequence[float],
    goal_m: Sequence[float],
    dim: int,
    cell_m: float,
    max_cells: int = 200_000,
) -> bool:
    """Whether the free space provably holds no path from ``start_m`` to ``goal_m``.

    Args:
        world: Collision world (its planning volume and centre region are used).
        start_m: Start CM0 position [m].
        goal_m: Goal CM0 position [m].
        dim: 2 (granite: z fixed at the start's) or 3.
        cell_m: Grid cell size [m] (grown if the region would need more than ``max_cells``).
        max_cells: Cap on the number of grid cells.

    Returns:
        ``True`` only when disconnection is proven; ``False`` means "maybe connected".
    """
    lo = np.asarray(world.center_region.min_m[:dim], dtype=float)
    hi = np.asarray(world.center_region.max_m[:dim], dtype=float)
    span = np.maximum(hi - lo, 1e-9)
    cell = max(cell_m, float(np.prod(span) / max_cells) ** (1.0 / dim))
    shape = tuple(math.ceil(s / cell) for s in span)
    half_diag = 0.5 * cell * math.sqrt(dim)
    z0 = float(start_m[2]) if dim == 2 else 0.0

    def index(p: Sequence[float]) -> tuple[int, ...]:
        return tuple(
            min(n - 1, max(0, int((float(p[i]) - lo[i]) / cell))) for i, n in enumerate(shape)
        )

    passable: dict[tuple[int, ...], bool] = {}

    def is_passable(idx: tuple[int, ...]) -> bool:
        if idx not in passable:
            c = [lo[i] + (idx[i] + 0.5) * cell for i in range(dim)]
            x, y, z = (c[0], c[1], z0) if dim == 2 else (c[0], c[1], c[2])
            passable[idx] = world.distance_m(x, y, z) > -half_diag
        return passable[idx]

    start, goal = index(start_m), index(goal_m)
    if not is_passable(start) or not is_passable(goal):
        return False  # endpoint validity is reported elsewhere; claim nothing here
    steps = [d for d in itertools.product((-1, 0, 1), repeat=dim) if any(d)]
    seen = {start}
    queue = deque([start])
    while queue:
        cur = queue.popleft()
        if cur == goal:
            return False
        for d in steps:
            nxt = tuple(c + s for c, s in zip(cur, d, strict=True))
            if any(v < 0 or v >= n for v, n in zip(nxt, shape, strict=True)) or nxt in seen:
                continue
            seen.add(nxt)
            if is_passable(nxt):
                queue.append(nxt)
    return True
