r"""Proof that a path exists: a chain of free balls between two robot positions.

The signed distance ``d`` of the planning volume is 1-Lipschitz in the
translation, so with CM0 anywhere in the ball of radius ``d(p) - c`` around a
position ``p`` the volume is free by more than ``c``; the balls around two
positions ``p, q`` cover the segment between them when
``(d(p) - c) + (d(q) - c) > |p - q|``. A best-first search over a cubic
lattice anchored at the start looks for such a chain to the goal, inside the
collision world's centre region (a box, so the segments stay in it). Finding
one proves that a path with clearance ``c`` exists; not finding one (the
lattice is finite) proves nothing. It is the counterpart of
:func:`rattle6d.planning.connectivity.provably_disconnected`, which proves the
opposite.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Sequence

import numpy as np

from rattle6d.collision.world import CollisionWorld


def balls_join(
    world: CollisionWorld,
    start_m: Sequence[float],
    goal_m: Sequence[float],
    *,
    clearance_m: float = 0.0,
    cell_m: float = 0.05,
    max_points: int = 300_000,
) -> bool:
    """Whether a chain of free balls joins two CM0 positions (see the module docstring).

    Args:
        world: Collision world (its planning volume and centre region).
        start_m: Start CM0 position [m].
        goal_m: Goal CM0 position [m].
        clearance_m: Clearance the path must keep [m].
        cell_m: Lattice spacing [m].
        max_points: Cap on the lattice points queried (``False`` when reached).

    Returns:
        ``True`` only when a chain is found: a path of clearance ``clearance_m`` exists.
    """
    p0 = np.asarray(start_m, dtype=float)
    goal = np.asarray(goal_m, dtype=float)

    def radius(p: np.ndarray) -> float:
        if not world.in_center_region(*p):
            return -1.0
        return world.distance_m(*p) - clearance_m

    r_goal = radius(goal)
    if r_goal <= 0.0:
        return False
    radii: dict[tuple[int, int, int], float] = {(0, 0, 0): radius(p0)}
    if radii[(0, 0, 0)] <= 0.0:
        return False
    steps = [s for s in itertools.product((-1, 0, 1), repeat=3) if any(s)]
    lengths = {s: cell_m * math.sqrt(s[0] ** 2 + s[1] ** 2 + s[2] ** 2) for s in steps}
    tie = itertools.count()
    heap = [(float(np.linalg.norm(goal - p0)), next(tie), (0, 0, 0))]
    closed: set[tuple[int, int, int]] = set()
    while heap and len(radii) < max_points:
        h, _, k = heapq.heappop(heap)
        if k in closed:
            continue
        closed.add(k)
        r = radii[k]
        if h < r + r_goal:
            return True
        for s in steps:
            n = (k[0] + s[0], k[1] + s[1], k[2] + s[2])
            if n in closed:
                continue
            q = p0 + cell_m * np.asarray(n, dtype=float)
            if n not in radii:
                radii[n] = radius(q)
            if radii[n] > 0.0 and r + radii[n] > lengths[s]:
                heapq.heappush(heap, (float(np.linalg.norm(goal - q)), next(tie), n))
    return False
