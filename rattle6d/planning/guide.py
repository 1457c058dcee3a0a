r"""Corridor guide of the kinodynamic RRT: extension targets drawn along a chain of free balls.

Long ISS routes cross two hatches, narrow passages for a robot carrying a bag:
uniform samples over the box around three modules mostly fall in walls or in
the wrong module, and the RRT's tree rarely threads the second hatch within
its budget. A chain of free balls from the start to the goal
(:func:`~rattle6d.collision.reachability.ball_chain`, at the clearance the
planner needs at rest) is a proof that the positions join, and its balls are
a corridor that holds a path. The guide draws a share ``guide_bias`` of the
RRT's extension targets from it: a ball picked uniformly along the chain
(lattice points are evenly spaced, so this is uniform in arc length), a
position uniform in that ball (free by construction), a velocity uniform in
the state bounds. The rest are the usual goal samples (OMPL's 5 %) and uniform
samples, so the planner stays probabilistically complete and every edge is
still checked by the same validity checker; only where the tree is pulled
changes.

OMPL's control RRT draws its targets either from the state sampler or, with
probability ``goal bias``, from the goal; the Python bindings expose the
latter only (a Python state sampler is not called), so the goal region draws
the corridor targets (:meth:`CorridorSampler.sample`) and the RRT's goal bias
is raised to ``guide_bias + 0.05``.

The chain exists only where the lattice resolves the passage (two balls one
step apart overlap when the clearance there exceeds half a step, 2.5 cm on the
ISS); without one, or when the capped search gives up, every attempt is a
plain RRT's.

Determinism: the chain depends on the world and the endpoints only; the
targets come from a NumPy generator seeded with the planner seed, drawn in the
RRT's own (deterministic) order.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from rattle6d.collision.reachability import ball_chain

if TYPE_CHECKING:
    from rattle6d.planning.kinorrt import KinoPlanner

#: Share of the RRT's targets that are the goal itself (OMPL's default goal bias).
GOAL_SHARE = 0.05
#: Lattice spacing of the chain search [m] (granite table, ISS).
CELL_M = {2: 0.02, 3: 0.05}
#: Cap on the lattice points the chain search queries (a bounded setup cost).
MAX_POINTS = 30_000
#: Balls either side of a ball whose chord gives the corridor's direction there.
TANGENT_SPAN = 4


@dataclass(frozen=True, eq=False)
class Guide:
    """The corridor of one query: a chain of free balls, or why there is none.

    Attributes:
        centers_m: Ball centres, shape ``(K, dim)`` [m] (empty when not found).
        radii_m: Ball radii (free beyond the clearance), shape ``(K,)`` [m].
        clearance_m: Clearance the balls keep [m].
        time_s: Wall time of the chain search [s].
        distance_queries: Signed-distance queries of the search.
    """

    centers_m: np.ndarray
    radii_m: np.ndarray
    clearance_m: float
    time_s: float
    distance_queries: int

    @property
    def found(self) -> bool:
        """Whether a chain joins the start to the goal."""
        return len(self.radii_m) > 0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no ball list)."""
        k = len(self.radii_m)
        return {
            "found": self.found,
            "balls": k,
            "length_m": float(np.sum(np.linalg.norm(np.diff(self.centers_m, axis=0), axis=1)))
            if k > 1
            else 0.0,
            "min_radius_m": float(self.radii_m.min()) if k else None,
            "clearance_m": self.clearance_m,
            "time_s": self.time_s,
            "distance_queries": self.distance_queries,
        }


def corridor_guide(
    planner: KinoPlanner, start_m: Sequence[float], goal_m: Sequence[float]
) -> Guide:
    """The chain of free balls of a query, at the clearance the planner needs at rest.

    Args:
        planner: The planner (collision world, dimension, check period).
        start_m: Start CM0 position (``dim`` components).
        goal_m: Goal CM0 position.

    Returns:
        The guide (``found`` is false when the capped search found no chain).
    """
    d = planner.dim
    # sweep margin at rest: a state is valid at speed v when d > c0 + c1 v
    clearance = 0.5 * planner.accel_norm_mps2 * planner.step_s**2
    t0 = time.perf_counter()
    queries = planner.collision.distance_queries
    chain = ball_chain(
        planner.collision,
        planner._xyz(start_m),
        planner._xyz(goal_m),
        clearance_m=clearance,
        cell_m=CELL_M[d],
        max_points=MAX_POINTS,
        dim=d,
    )
    dt = time.perf_counter() - t0
    if chain is None:
        spent = planner.collision.distance_queries - queries
        return Guide(np.zeros((0, d)), np.zeros(0), clearance, dt, spent)
    return Guide(
        chain.centers_m[:, :d].copy(), chain.radii_m.copy(), clearance, dt, chain.distance_queries
    )


class CorridorSampler:
    """Extension targets: the goal, or a state in a ball of the guide (see the module docstring).

    Args:
        guide: A found guide (``None``: the goal only).
        goal_m: Goal centre (``dim`` components).
        guide_share: Share of the calls that return a corridor state, in [0, 1).
        velocity_weight_s: Weight of the stored velocities [s].
        max_speed_mps: Speed limit [m/s].
        speed_per_margin_s: Growth of the sweep margin with speed ``c1`` [s]: a
            state at a ball's centre is valid below the speed ``radius / c1``.
        seed: Seed of the generator.
    """

    def __init__(
        self,
        guide: Guide | None,
        goal_m: Sequence[float],
        guide_share: float,
        velocity_weight_s: float,
        max_speed_mps: float,
        speed_per_margin_s: float,
        seed: int,
    ) -> None:
        self.dim = len(goal_m)
        self.goal = [float(x) for x in goal_m]
        self.guide = guide if guide is not None and guide.found else None
        self.share = guide_share if self.guide is not None else 0.0
        self.w = float(velocity_weight_s)
        self.rng = np.random.default_rng(seed)
        #: Corridor targets drawn.
        self.drawn = 0
        if self.guide is not None:
            c, r = self.guide.centers_m, self.guide.radii_m
            # direction of travel: the chain's chord over a few balls either side
            n = len(r)
            ahead = c[np.minimum(np.arange(n) + TANGENT_SPAN, n - 1)]
            behind = c[np.maximum(np.arange(n) - TANGENT_SPAN, 0)]
            t = ahead - behind
            self.tangent = t / np.maximum(np.linalg.norm(t, axis=1), 1e-12)[:, None]
            # the fastest speed the sweep margin allows at the centre: r > c1 v
            self.top_speed = np.minimum(max_speed_mps, r / speed_per_margin_s)

    def sample(self, st) -> None:
        """Write a target state into the OMPL state ``st`` (stored velocity units)."""
        d = self.dim
        g = self.guide
        if g is None or self.rng.random() >= self.share:
            for i in range(d):
                st[i] = self.goal[i]
                st[d + i] = 0.0
            return
        self.drawn += 1
        rng = self.rng
        k = int(rng.integers(len(g.radii_m)))
        direction = rng.normal(size=d)
        direction /= max(float(np.linalg.norm(direction)), 1e-12)
        r = float(g.radii_m[k]) * rng.random() ** (1.0 / d)
        c = g.centers_m[k]
        v = self.tangent[k] * (self.top_speed[k] * rng.random() * self.w)
        for i in range(d):
            st[i] = float(c[i] + r * direction[i])
            st[d + i] = float(v[i])


def rrt_goal_bias(guide_bias: float, guided: bool) -> tuple[float, float]:
    """The RRT's goal bias and the corridor share of its goal samples.

    Args:
        guide_bias: Share of all targets drawn from the corridor.
        guided: Whether a corridor is available.

    Returns:
        ``(goal bias, corridor share of the goal samples)``; without a corridor,
        OMPL's default bias and no corridor share.
    """
    if not guided or guide_bias <= 0.0:
        return GOAL_SHARE, 0.0
    bias = min(guide_bias + GOAL_SHARE, 1.0)
    return bias, 1.0 - GOAL_SHARE / bias
