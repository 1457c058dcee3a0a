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

:func:`ball_chain` returns the chain itself (the global planner's guide,
:mod:`rattle6d.planning.guide`); :func:`balls_join` only whether there is one.
On the granite table (``dim = 2``) the lattice is a square one in the plane of
the start.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rattle6d.collision.world import CollisionWorld


@dataclass(frozen=True, eq=False)
class BallChain:
    """A chain of free balls from a start to a goal position.

    Attributes:
        centers_m: Ball centres, start first and goal last, shape ``(K, 3)`` [m].
        radii_m: Their radii ``d - c`` (all > 0), shape ``(K,)`` [m]; consecutive
            balls overlap, so their union holds a path from start to goal.
        clearance_m: Clearance ``c`` the radii are measured beyond [m].
        distance_queries: Signed-distance queries the search made.
    """

    centers_m: np.ndarray
    radii_m: np.ndarray
    clearance_m: float
    distance_queries: int


def ball_chain(
    world: CollisionWorld,
    start_m: Sequence[float],
    goal_m: Sequence[float],
    *,
    clearance_m: float = 0.0,
    cell_m: float = 0.05,
    max_points: int = 300_000,
    dim: int = 3,
) -> BallChain | None:
    """A chain of free balls joining two CM0 positions (see the module docstring).

    Args:
        world: Collision world (its planning volume and centre region).
        start_m: Start CM0 position [m] (3 components).
        goal_m: Goal CM0 position [m].
        clearance_m: Clearance the path must keep [m].
        cell_m: Lattice spacing [m].
        max_points: Cap on the lattice points queried (``None`` when reached).
        dim: 3, or 2 for a lattice in the plane ``z = start_m[2]``.

    Returns:
        The chain (start, lattice points, goal), or ``None`` when none was found.
    """
    p0 = np.asarray(start_m, dtype=float)
    goal = np.asarray(goal_m, dtype=float)
    queries = [0]

    def radius(p: np.ndarray) -> float:
        if not world.in_center_region(*p):
            return -1.0
        queries[0] += 1
        return world.distance_m(*p) - clearance_m

    r_goal = radius(goal)
    if r_goal <= 0.0:
        return None
    origin = (0, 0, 0)
    radii: dict[tuple[int, int, int], float] = {origin: radius(p0)}
    if radii[origin] <= 0.0:
        return None
    steps = [(*s, 0)[:3] for s in itertools.product((-1, 0, 1), repeat=dim) if any(s)]
    lengths = {s: cell_m * math.sqrt(s[0] ** 2 + s[1] ** 2 + s[2] ** 2) for s in steps}
    tie = itertools.count()
    heap = [(float(np.linalg.norm(goal - p0)), next(tie), origin)]
    parent: dict[tuple[int, int, int], tuple[int, int, int]] = {}
    closed: set[tuple[int, int, int]] = set()
    while heap and len(radii) < max_points:
        h, _, k = heapq.heappop(heap)
        if k in closed:
            continue
        closed.add(k)
        r = radii[k]
        if h < r + r_goal:
            keys = [k]
            while keys[-1] != origin:
                keys.append(parent[keys[-1]])
            keys.reverse()
            centers = [p0 + cell_m * np.asarray(n, dtype=float) for n in keys]
            return BallChain(
                np.array([*centers, goal]),
                np.array([radii[n] for n in keys] + [r_goal]),
                float(clearance_m),
                queries[0],
            )
        for s in steps:
            n = (k[0] + s[0], k[1] + s[1], k[2] + s[2])
            if n in closed:
                continue
            q = p0 + cell_m * np.asarray(n, dtype=float)
            if n not in radii:
                radii[n] = radius(q)
            if radii[n] > 0.0 and r + radii[n] > lengths[s]:
                if n not in parent:
                    parent[n] = k
                heapq.heappush(heap, (float(np.linalg.norm(goal - q)), next(tie), n))
    return None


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
    chain = ball_chain(
        world, start_m, goal_m, clearance_m=clearance_m, cell_m=cell_m, max_points=max_points
    )
    return chain is not None
