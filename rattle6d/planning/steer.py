r"""Closed-form steer of the double integrator between two states, as constant-force edges.

Each world axis is a 1-D double integrator with ``|a| <= a_max`` and
``|v| <= v_b``. Its profiles are bang-bang or bang-coast-bang: accelerate with
``+-a``, possibly coast at ``+-v_b``, accelerate with ``-+a``.

* :func:`min_time_1d` is the time-optimal profile. With the first sign
  ``+`` (the other is the mirror image), the switching speed solves
  :math:`v_p^2 = a D + (v_0^2 + v_1^2)/2`; above ``v_b`` the profile coasts.
* :func:`min_accel_1d` is the profile of a *given* duration ``T`` with the
  least acceleration (the synchronisation of Hauser and Ng-Thow-Hing, "Fast
  smoothing of manipulator trajectories using optimal bounded-acceleration
  shortcuts", ICRA 2010). Without coasting, ``a`` is the non-negative root of
  :math:`T^2 a^2 + (2 T (v_0 + v_1) - 4 D) a - (v_0 - v_1)^2 = 0`; coasting at
  ``v_b``, :math:`a = ((v_b - v_0)^2 + (v_b - v_1)^2) / (2 (v_b T - D))`.

:func:`steer` takes the slowest axis' minimum time, gives every axis a
least-acceleration profile of that duration (a rest-to-rest steer is then a
straight line) and merges the switching times into edges of constant world
force, so the result is exactly a chain of :class:`~rattle6d.planning.global_plan.GlobalPlan`
edges. The speed limit is a norm: each axis gets a bound ``v_b,i`` with
:math:`\sum_i v_{b,i}^2 = v_{max}^2` (at least its end speeds, the rest
shared in proportion to the squared direction cosines of the displacement),
so no velocity along the steer exceeds it. A duration for which some axis has
no profile within its bounds (the 1-D problem can have infeasible intervals)
is stretched by a fixed sequence of factors; the steer fails after the last.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

_REL = 1e-9
#: Durations tried after the minimum one, as factors of it.
STRETCH_FACTORS = (1.0, 1.01, 1.03, 1.06, 1.1, 1.2, 1.35, 1.5, 1.75, 2.0)

Profile = tuple[tuple[float, float], ...]
"""1-D profile: ``(duration [s], acceleration [m/s^2])`` pieces."""


@dataclass(frozen=True)
class Steer:
    """A steer: constant-force edges from one state to another.

    Attributes:
        states: Nodes ``[p, v]``, shape ``(k + 1, 2 d)``; the first is the start state.
        forces_N: World force on each edge, shape ``(k, d)``.
        durations_s: Edge durations, shape ``(k,)``.
    """

    states: np.ndarray
    forces_N: np.ndarray
    durations_s: np.ndarray

    @property
    def duration_s(self) -> float:
        """Total duration [s]."""
        return float(np.sum(self.durations_s))


def _profile_end(profile: Profile, v0: float) -> tuple[float, float]:
    x, v = 0.0, v0
    for t, a in profile:
        x += v * t + 0.5 * a * t * t
        v += a * t
    return x, v


def _valid(profile: Profile, d: float, v0: float, v1: float, scale: float) -> bool:
    for t, _ in profile:
        if t < -_REL * scale:
            return False
    x, v = _profile_end(profile, v0)
    tol = 1e-9 * max(1.0, abs(d)) + 1e-12
    return abs(x - d) <= tol and abs(v - v1) <= 1e-9 * max(1.0, abs(v1)) + 1e-12


def min_time_1d(d: float, v0: float, v1: float, a: float, vb: float) -> float:
    """Least duration of a 1-D move of ``d`` from speed ``v0`` to ``v1`` [s] (inf if none).

    Args:
        d: Displacement [m].
        v0: Start velocity [m/s].
        v1: End velocity [m/s].
        a: Acceleration bound (> 0) [m/s^2].
        vb: Velocity bound (>= |v0|, |v1|) [m/s].
    """
    if abs(v0) > vb * (1 + _REL) or abs(v1) > vb * (1 + _REL):
        return math.inf
    best = math.inf
    for sign in (1.0, -1.0):
        dd, w0, w1 = sign * d, sign * v0, sign * v1
        vp2 = a * dd + 0.5 * (w0 * w0 + w1 * w1)
        if vp2 < 0.0:
            continue
        vp = math.sqrt(vp2)
        if vp < max(w0, w1) - _REL * max(vb, 1e-12):
            continue
        if vp <= vb:
            t = (2.0 * vp - w0 - w1) / a
        else:
            coast = (dd - (vb * vb - w0 * w0) / (2 * a) - (vb * vb - w1 * w1) / (2 * a)) / vb
            t = (2.0 * vb - w0 - w1) / a + coast
        best = min(best, max(t, 0.0))
    return best


def min_accel_1d(
    duration_s: float, d: float, v0: float, v1: float, vb: float
) -> tuple[float, Profile] | None:
    """Least-acceleration 1-D profile of a given duration (see the module docstring).

    Args:
        duration_s: Duration ``T`` (> 0) [s].
        d: Displacement [m].
        v0: Start velocity [m/s].
        v1: End velocity [m/s].
        vb: Velocity bound [m/s].

    Returns:
        ``(a, profile)`` with the acceleration magnitude and the pieces, or ``None``.
    """
    T = duration_s
    scale = max(T, 1.0)
    if abs(v0 - v1) <= 1e-15 and abs(d - v0 * T) <= 1e-12 * max(1.0, abs(d)):
        return 0.0, ((T, 0.0),)
    best: tuple[float, Profile] | None = None
    for sign in (1.0, -1.0):
        dd, w0, w1 = sign * d, sign * v0, sign * v1
        # bang-bang, first +a then -a (in the mirrored frame)
        b = 2.0 * T * (w0 + w1) - 4.0 * dd
        dv2 = (w0 - w1) ** 2
        root = math.sqrt(b * b + 4.0 * T * T * dv2)
        a = (-b + root) / (2 * T * T) if b <= 0.0 else 2.0 * dv2 / (b + root)
        if a > 0.0:
            vp = 0.5 * (a * T + w0 + w1)
            if vp <= vb * (1 + _REL):
                t1 = (vp - w0) / a
                prof = ((t1, sign * a), (T - t1, -sign * a))
                if (best is None or a < best[0]) and _valid(prof, d, v0, v1, scale):
                    best = (a, prof)
        # bang-coast-bang, coasting at +vb (mirrored)
        gap = vb * T - dd
        if gap > 0.0:
            a = ((vb - w0) ** 2 + (vb - w1) ** 2) / (2.0 * gap)
            if a > 0.0:
                t1, t3 = (vb - w0) / a, (vb - w1) / a
                prof = ((t1, sign * a), (T - t1 - t3, 0.0), (t3, -sign * a))
                if (best is None or a < best[0]) and _valid(prof, d, v0, v1, scale):
                    best = (a, prof)
    return best


def axis_speed_bounds(
    dp: Sequence[float], v0: Sequence[float], v1: Sequence[float], max_speed_mps: float
) -> list[float] | None:
    """Per-axis speed bounds whose norm is the speed limit (``None`` if the ends forbid it)."""
    low2 = [max(a * a, b * b) for a, b in zip(v0, v1, strict=True)]
    spare = max_speed_mps * max_speed_mps - sum(low2)
    if spare < 0.0:
        return None
    n2 = sum(x * x for x in dp)
    u2 = [x * x / n2 for x in dp] if n2 > 1e-24 else [1.0 / len(dp)] * len(dp)
    return [math.sqrt(lo + spare * u) for lo, u in zip(low2, u2, strict=True)]


def duration_lower_bound_s(
    x0: Sequence[float], x1: Sequence[float], accel_bound_mps2: float, max_speed_mps: float
) -> float:
    """Lower bound of :func:`steer`'s duration: its slowest axis under the speed limit alone."""
    dim = len(x0) // 2
    return max(
        min_time_1d(
            float(x1[i]) - float(x0[i]),
            float(x0[dim + i]),
            float(x1[dim + i]),
            accel_bound_mps2,
            max_speed_mps,
        )
        for i in range(dim)
    )


def steer(
    x0: Sequence[float],
    x1: Sequence[float],
    accel_bound_mps2: float,
    max_speed_mps: float,
    mass_kg: float,
) -> Steer | None:
    """Shortest-duration synchronised steer from ``x0`` to ``x1`` (``None`` if none found).

    Args:
        x0: Start state ``[p, v]`` (``2 d`` components).
        x1: End state ``[p, v]``.
        accel_bound_mps2: Bound on each world-axis acceleration component [m/s^2].
        max_speed_mps: Speed limit (norm) [m/s].
        mass_kg: Mass (forces = mass x acceleration) [kg].

    Returns:
        The edges; the last node equals ``x1`` to 1e-8 m and 1e-10 m/s (checked).
        When the end speeds leave no share of the speed norm for the other axes,
        every axis is bounded by the limit and the speed is checked at the nodes
        (the speed is convex along an edge, so the nodes bound it).
    """
    a0 = [float(x) for x in x0]
    a1 = [float(x) for x in x1]
    dim = len(a0) // 2
    dp = [a1[i] - a0[i] for i in range(dim)]
    v0, v1 = a0[dim:], a1[dim:]
    amax = accel_bound_mps2
    vb = axis_speed_bounds(dp, v0, v1, max_speed_mps) or [max_speed_mps] * dim
    t_min = max(min_time_1d(dp[i], v0[i], v1[i], amax, vb[i]) for i in range(dim))
    if not math.isfinite(t_min):
        return None
    if t_min <= 1e-9:
        if max(abs(a - b) for a, b in zip(a0, a1, strict=True)) > 1e-12:
            return None
        return Steer(np.array([a0]), np.zeros((0, dim)), np.zeros(0))
    for factor in STRETCH_FACTORS:
        T = t_min * factor
        profiles = []
        for i in range(dim):
            sol = min_accel_1d(T, dp[i], v0[i], v1[i], vb[i])
            if sol is None or sol[0] > amax * (1 + 1e-7):
                break
            profiles.append(sol[1])
        else:
            return _merge(a0, a1, profiles, amax, max_speed_mps, mass_kg)
    return None


def _merge(
    x0: list[float],
    x1: list[float],
    profiles: list[Profile],
    amax: float,
    vmax: float,
    mass_kg: float,
) -> Steer | None:
    """Edges of constant world force from per-axis profiles of one duration (checked)."""
    dim = len(profiles)
    ends = [list(itertools.accumulate(dt if dt > 0.0 else 0.0 for dt, _ in p)) for p in profiles]
    total = ends[0][-1]
    knots = [0.0]
    for t in sorted(t for e in ends for t in e[:-1]):
        if knots[-1] + 1e-9 < t < total - 1e-9:
            knots.append(t)
    knots.append(total)
    n = len(knots) - 1
    piece = [0] * dim
    limit2 = (vmax * (1 + 1e-12)) ** 2
    forces, states = [], [x0]
    x = x0
    for k in range(n):
        mid = 0.5 * (knots[k] + knots[k + 1])
        dt = knots[k + 1] - knots[k]
        f = [0.0] * dim
        nxt = [0.0] * (2 * dim)
        for i in range(dim):
            e, j = ends[i], piece[i]
            while j < len(e) - 1 and mid >= e[j]:
                j += 1
            piece[i] = j
            f[i] = min(max(profiles[i][j][1], -amax), amax) * mass_kg
            acc = f[i] / mass_kg
            nxt[i] = x[i] + x[dim + i] * dt + 0.5 * acc * dt * dt
            nxt[dim + i] = x[dim + i] + acc * dt
        if k < n - 1 and sum(v * v for v in nxt[dim:]) > limit2:
            return None
        forces.append(f)
        states.append(nxt)
        x = nxt
    for i in range(dim):
        if abs(x[i] - x1[i]) > 1e-8 or abs(x[dim + i] - x1[dim + i]) > 1e-10:
            return None
    return Steer(np.array(states), np.array(forces), np.diff(np.asarray(knots)))
