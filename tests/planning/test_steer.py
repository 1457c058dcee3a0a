"""Closed-form double-integrator steer: analytic times, optimality, limits, exact end states."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rattle6d.planning.steer import min_accel_1d, min_time_1d, steer

A, VMAX, M = 0.0124, 0.2, 16.0


def dense_check(s, dim, vmax=VMAX, a=A, m=M):
    """Own propagation at 25 samples per edge: force box, speed norm; returns the end state."""
    assert np.all(np.abs(s.forces_N) <= a * m * (1 + 1e-12))
    x = s.states[0].copy()
    for f, T in zip(s.forces_N, s.durations_s, strict=True):
        acc = f / m
        for t in np.linspace(0.0, T, 25):
            assert np.linalg.norm(x[dim:] + acc * t) <= vmax + 1e-12
        x = np.concatenate([x[:dim] + x[dim:] * T + 0.5 * acc * T * T, x[dim:] + acc * T])
    return x


@pytest.mark.parametrize("d", [0.3, 1.0, 4.0])
def test_rest_to_rest_minimum_time_is_the_textbook_one(d):
    # bang-bang if the peak speed sqrt(a d) stays below the bound, else bang-coast-bang
    vb = 0.1
    expected = 2 * math.sqrt(d / A) if math.sqrt(A * d) <= vb else d / vb + vb / A
    assert min_time_1d(d, 0.0, 0.0, A, vb) == pytest.approx(expected, rel=1e-12)
    assert min_time_1d(-d, 0.0, 0.0, A, vb) == pytest.approx(expected, rel=1e-12)


def test_minimum_time_is_minimal_and_feasible():
    rng = np.random.default_rng(3)
    for _ in range(300):
        d, v0, v1 = rng.uniform(-1, 1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)
        T = min_time_1d(d, v0, v1, A, 0.1)
        sol = min_accel_1d(T, d, v0, v1, 0.1)
        assert sol is not None and sol[0] == pytest.approx(A, rel=1e-6)  # uses the bound
        faster = min_accel_1d(0.995 * T, d, v0, v1, 0.1)
        assert faster is None or faster[0] > A  # no profile within the bound is faster
        x, v = 0.0, v0
        for t, a in sol[1]:
            assert t >= -1e-12 and abs(a) <= A * (1 + 1e-6)
            x, v = x + v * t + 0.5 * a * t * t, v + a * t
        assert x == pytest.approx(d, abs=1e-9) and v == pytest.approx(v1, abs=1e-12)


def test_rest_to_rest_steer_is_a_straight_segment_at_the_bounds():
    s = steer(np.array([0.0, 0.0, 0.0, 0.0]), np.array([2.0, 0.6, 0.0, 0.0]), A, VMAX, M)
    assert s is not None
    direction = np.array([2.0, 0.6]) / np.hypot(2.0, 0.6)
    for x in s.states:
        assert abs(direction[0] * x[1] - direction[1] * x[0]) < 1e-12  # on the line
    # the longer axis is bang-bang at the force bound: T = 2 sqrt(dx / a)
    assert s.duration_s == pytest.approx(2 * math.sqrt(2.0 / A), rel=1e-9)
    np.testing.assert_allclose(dense_check(s, 2), [2.0, 0.6, 0.0, 0.0], atol=1e-9)


@pytest.mark.parametrize("dim", [2, 3])
def test_random_steers_end_exactly_within_the_force_box_and_speed_norm(dim):
    rng = np.random.default_rng(dim)
    found = 0
    for _ in range(200):

        def state():
            v = rng.normal(size=dim)
            v *= rng.uniform(0.0, VMAX) / np.linalg.norm(v)
            return np.concatenate([rng.uniform(-1, 1, dim), v if rng.random() > 0.2 else 0 * v])

        x0, x1 = state(), state()
        s = steer(x0, x1, A, VMAX, M)
        if s is None:
            continue
        found += 1
        np.testing.assert_allclose(s.states[0], x0, atol=0)
        np.testing.assert_allclose(dense_check(s, dim), x1, atol=1e-8)
        # no axis can do better than its own minimum time
        vb = [VMAX] * dim
        assert s.duration_s >= max(
            min_time_1d(x1[i] - x0[i], x0[dim + i], x1[dim + i], A, vb[i]) for i in range(dim)
        ) * (1 - 1e-9)
    assert found >= 190  # the few failures: end speeds that leave no share of the norm
