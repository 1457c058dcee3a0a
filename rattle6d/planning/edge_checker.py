"""Collision check of constant-force edges, sample for sample the one the planner re-validates with.

An edge of duration ``T`` is checked at ``n = ceil(T / h_max)`` equal steps
(``h_max`` = the planner's check period) and every checked state must be free
by the sweep margin of :func:`~rattle6d.collision.edge.sweep_margin_m` at its
speed, exactly as :func:`~rattle6d.collision.edge.is_motion_free` does in the
planner's final re-validation, so an edge accepted here passes it, and no
motion can tunnel through a thin wall.

Fewer queries: the signed distance ``D`` at a queried position ``c`` is
1-Lipschitz in the translation, so a sample ``p`` with ``|p - c| + margin < D``
is free by its margin without a query (the test of
:meth:`~rattle6d.collision.world.CollisionWorld.is_free`'s cache). The checker
keeps the ball of every query it made and tests all the samples of a chain
against all of them at once; the answer is the exact test's.
"""

from __future__ import annotations

import numpy as np

from rattle6d.collision.world import CollisionWorld

#: Safety on the signed distance reused for the later samples [m] (as the world's cache).
_SLACK_M = 1e-6


class EdgeChecker:
    """Checks chains of constant-force edges against one collision world.

    Args:
        world: The planner's collision world (robot volume grown by the margin).
        dim: 2 (granite) or 3 (ISS).
        z_plane_m: CM0 height on the granite table [m].
        mass_kg: Mass turning forces into accelerations [kg].
        period_s: Largest time between two checked states [s].
        accel_norm_mps2: Bound on the acceleration norm [m/s^2].
    """

    def __init__(
        self,
        world: CollisionWorld,
        dim: int,
        z_plane_m: float,
        mass_kg: float,
        period_s: float,
        accel_norm_mps2: float,
    ) -> None:
        self.world = world
        self.dim = dim
        self.z_plane_m = float(z_plane_m)
        self.mass_kg = float(mass_kg)
        self.period_s = float(period_s)
        self.accel_norm_mps2 = float(accel_norm_mps2)
        region = world.center_region
        self._lo = np.asarray(region.min_m[:dim], dtype=float) - 1e-9
        self._hi = np.asarray(region.max_m[:dim], dtype=float) + 1e-9
        #: Number of edge chains checked.
        self.checks = 0
        #: Signed-distance queries made.
        self.queries = 0
        # free balls of the queries so far: (centre, signed distance - slack)
        self._centres = np.zeros((64, dim))
        self._radii = np.zeros(64)
        self._n_balls = 0

    def samples(
        self, states: np.ndarray, forces_N: np.ndarray, durations_s: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Checked positions of a chain of edges and the margin each needs [m].

        Edge ``k`` contributes its ``n_k + 1`` samples ``t = T_k j / n_k`` (its
        end is also the next edge's start: both are checked, as edge by edge).
        """
        d = self.dim
        T = np.asarray(durations_s, dtype=float)
        n = np.maximum(1, np.ceil(T / self.period_s - 1e-9)).astype(int)
        h = T / n
        edge = np.repeat(np.arange(len(T)), n + 1)
        j = np.arange(len(edge)) - np.repeat(np.cumsum(n + 1) - (n + 1), n + 1)
        t = (T[edge] * j / n[edge])[:, None]
        x = np.asarray(states, dtype=float)[edge]
        a = np.asarray(forces_N, dtype=float)[edge] / self.mass_kg
        # the operations of global_plan.propagate, so the samples of the re-validation
        p = x[:, :d] + x[:, d:] * t + 0.5 * a * t * t
        v = x[:, d:] + a * t
        hk = h[edge]
        margin = 0.5 * hk * (np.linalg.norm(v, axis=1) + self.accel_norm_mps2 * hk)
        return p, margin

    def edge_is_free(self, state: np.ndarray, force_N: np.ndarray, duration_s: float) -> bool:
        """Whether one edge from ``state`` under ``force_N`` for ``duration_s`` is free."""
        return self._free(
            *self.samples(
                np.asarray(state)[None], np.asarray(force_N)[None], np.array([float(duration_s)])
            )
        )

    def chain_is_free(
        self, states: np.ndarray, forces_N: np.ndarray, durations_s: np.ndarray
    ) -> bool:
        """Whether every edge of a chain (``states[k]`` -> ``states[k + 1]``) is free."""
        self.checks += 1
        if not len(durations_s):
            return True
        return self._free(*self.samples(states, forces_N, durations_s))

    def _free(self, p: np.ndarray, margin: np.ndarray) -> bool:
        if np.any(p < self._lo) or np.any(p > self._hi):
            return False
        covered = np.zeros(len(p), dtype=bool)
        nb = self._n_balls
        if nb:
            # balls that can cover a sample: reach the samples' bounding box
            c, r = self._centres[:nb], self._radii[:nb]
            out = np.maximum(np.maximum(p.min(axis=0) - c, c - p.max(axis=0)), 0.0)
            near = np.flatnonzero(np.linalg.norm(out, axis=1) < r)
            if len(near):
                gap = np.linalg.norm(p[:, None, :] - c[near][None], axis=2)
                covered = np.any(gap + margin[:, None] < r[near][None], axis=1)
        distance = self.world.distance_m
        z0 = self.z_plane_m
        for k in np.flatnonzero(~covered).tolist():
            if covered[k]:
                continue
            x = p[k]
            self.queries += 1
            big_d = distance(x[0], x[1], z0) if self.dim == 2 else distance(x[0], x[1], x[2])
            if not big_d > margin[k]:
                return False
            self._add_ball(x, big_d - _SLACK_M)
            covered[k:] |= np.linalg.norm(p[k:] - x, axis=1) + margin[k:] < big_d - _SLACK_M
        return True

    def _add_ball(self, centre: np.ndarray, radius: float) -> None:
        if self._n_balls == len(self._radii):
            self._centres = np.vstack([self._centres, np.zeros_like(self._centres)])
            self._radii = np.concatenate([self._radii, np.zeros_like(self._radii)])
        self._centres[self._n_balls] = centre
        self._radii[self._n_balls] = radius
        self._n_balls += 1
