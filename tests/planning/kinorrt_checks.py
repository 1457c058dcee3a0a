"""Independent re-validation of a global plan (no rattle6d collision or propagation code)."""

from __future__ import annotations

import math

import coal
import numpy as np

from rattle6d.scenario import Scenario
from rattle6d.world.geometry import BoxObstacle, CylinderObstacle, EllipsoidObstacle


def _quat_to_matrix(q):
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _surface_samples(geometry) -> np.ndarray:
    """Points on the boundary of a part (corners, edge and face midpoints, rims)."""
    if isinstance(geometry, coal.Box):
        h = np.asarray(geometry.halfSide)
        g = np.array([[i, j, k] for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)])
        return g * h
    if isinstance(geometry, coal.Cylinder):
        a = np.linspace(0, 2 * np.pi, 16, endpoint=False)
        r, h = geometry.radius, geometry.halfLength
        return np.vstack(
            [np.column_stack([r * np.cos(a), r * np.sin(a), np.full(16, z)]) for z in (-h, 0.0, h)]
        )
    r = geometry.radius
    return np.array([[r, 0, 0], [-r, 0, 0], [0, r, 0], [0, -r, 0], [0, 0, r], [0, 0, -r]])


def _obstacle_geometry(o):
    if isinstance(o, BoxObstacle):
        return coal.Box(*o.size_m)
    if isinstance(o, CylinderObstacle):
        return coal.Cylinder(o.radius_m, o.length_m)
    if isinstance(o, EllipsoidObstacle):
        return coal.Ellipsoid(*o.radii_m)
    return coal.Sphere(o.radius_m)


def independent_check(
    plan, scenario: Scenario, parts, travel_m: float = 0.005, obstacles=None
) -> float:
    """Assert a plan is dynamically feasible and collision-free; return its min speed margin.

    Checks: dynamics by own closed-form propagation, force and speed bounds, every
    robot part (at the start attitude) against every obstacle and keep-out box with
    pairwise Coal collide, and part boundary samples inside the keep-in union, at one
    sample per ``travel_m`` of travel.
    """
    assert plan.solved, plan.message
    d = 2 if scenario.mode.name == "granite" else 3
    m = plan.mass_kg
    states, controls, durations = plan.states, plan.controls_N, plan.durations_s
    assert states.shape == (len(durations) + 1, 2 * d) and controls.shape == (len(durations), d)
    np.testing.assert_allclose(states[0, :d], scenario.start.position_m[:d], atol=1e-12)
    vmax = scenario.limits.velocity_mps
    fmax = plan.force_bound_N
    assert fmax <= min(scenario.limits.force_body_N[:d]) / math.sqrt(d) + 1e-12
    R = _quat_to_matrix(scenario.start.attitude_quat_xyzw)
    obstacles = scenario.world.obstacles if obstacles is None else obstacles
    world_objs = [
        (_obstacle_geometry(o), coal.Transform3s(o.rotation, np.asarray(o.center_m)))
        for o in obstacles
    ]
    world_objs += [
        (coal.Box(*b.size_m), coal.Transform3s(np.eye(3), np.asarray(b.center_m)))
        for b in scenario.world.keep_out
    ]
    z0 = scenario.start.position_m[2]
    req, res = coal.CollisionRequest(), coal.CollisionResult()
    samples = [
        (
            _surface_samples(p.geometry) @ (R @ p.placement_in_body[:3, :3]).T
            + R @ p.placement_in_body[:3, 3]
        )
        for p in parts
    ]
    for k, (x0, f, T) in enumerate(zip(states[:-1], controls, durations, strict=True)):
        assert np.all(np.abs(f) <= fmax * (1 + 1e-12)), f"edge {k}: force {f}"
        a = f / m
        p0, v0 = x0[:d], x0[d:]
        end = np.concatenate([p0 + v0 * T + 0.5 * a * T * T, v0 + a * T])
        np.testing.assert_allclose(end, states[k + 1], atol=1e-7, err_msg=f"edge {k} dynamics")
        n = max(2, math.ceil((np.linalg.norm(v0) + np.linalg.norm(a) * T) * T / travel_m) + 1)
        for t in np.linspace(0.0, T, n):
            p = p0 + v0 * t + 0.5 * a * t * t
            v = v0 + a * t
            assert np.linalg.norm(v) <= vmax + 1e-9, f"edge {k}: speed {np.linalg.norm(v)}"
            pos = np.array([p[0], p[1], z0]) if d == 2 else p
            for part, pts in zip(parts, samples, strict=True):
                pose = coal.Transform3s(
                    R @ part.placement_in_body[:3, :3], pos + R @ part.placement_in_body[:3, 3]
                )
                for geom, tf in world_objs:
                    res.clear()
                    assert not coal.collide(part.geometry, pose, geom, tf, req, res), (
                        f"edge {k}, t {t:.2f}: part {part.name} hits an obstacle at {pos}"
                    )
                inside = np.any([b.contains(pts + pos) for b in scenario.world.keep_in], axis=0)
                assert inside.all(), f"edge {k}, t {t:.2f}: part {part.name} leaves the keep-in"
    goal = scenario.goal
    assert np.linalg.norm(states[-1, :d] - np.asarray(goal.position_m[:d])) < goal.tolerance_m
    assert np.linalg.norm(states[-1, d:]) < scenario.global_planner.goal_velocity_tolerance_mps
    return float(vmax - max(np.linalg.norm(s[d:]) for s in states))
