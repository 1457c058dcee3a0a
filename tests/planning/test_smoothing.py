"""Post-processing of global plans: valid, shorter, faster, deterministic; never through a wall."""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pytest
from kinorrt_checks import independent_check

from rattle6d.collision import is_motion_free
from rattle6d.exceptions import ScenarioError
from rattle6d.loop.components import build_global_planner, scenario_parts
from rattle6d.model.limits import Limits
from rattle6d.planning import GlobalPlan, KinoPlanner, PlanStatus
from rattle6d.planning.edge_checker import EdgeChecker
from rattle6d.planning.global_plan import propagate
from rattle6d.planning.global_settings import GlobalPlannerSettings as PlannerSettings
from rattle6d.planning.shortcut import Chain
from rattle6d.planning.smoothing import SmoothingStatus, chain_plan, smooth_plan
from rattle6d.planning.steer import steer
from rattle6d.planning.time_shortcut import Edges, shortcut_times
from rattle6d.scenario import load_scenario, with_clutter_seed
from rattle6d.world import AlignedBox, BoxObstacle, World

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@dataclass(frozen=True)
class Part:
    name: str
    geometry: coal.CollisionGeometry
    placement_in_body: np.ndarray


@pytest.fixture(scope="module")
def clutter():
    base = load_scenario(SCENARIOS / "granite_clutter.toml")
    return base, scenario_parts(base)


def solve(scenario, parts, seed, **changes):
    s = dataclasses.replace(
        scenario, global_planner=dataclasses.replace(scenario.global_planner, **changes)
    )
    kp = build_global_planner(s, parts)
    return kp, kp.solve(s.start.position_m, s.start.velocity_mps, s.goal, seed=seed)


@pytest.mark.parametrize("world_seed", [0, 1, 2])
def test_clutter_plans_are_valid_shorter_and_faster(clutter, world_seed):
    base, parts = clutter
    s = with_clutter_seed(base, world_seed)
    _, plan = solve(s, parts, world_seed + 1)
    report = plan.extras["smoothing"]
    assert plan.solved and report["status"] == SmoothingStatus.SMOOTHED.value
    independent_check(plan, s, parts)  # dynamics, force box, speed norm, dense collision
    assert plan.path_length_m == pytest.approx(report["length_m"], rel=1e-12)
    assert report["length_m"] <= report["raw_length_m"]
    assert plan.duration_s == report["duration_s"] <= report["shortcut_duration_s"]
    assert report["shortcut_duration_s"] <= report["raw_duration_s"]
    assert plan.solve_time_s == pytest.approx(
        plan.extras["ompl_solve_time_s"] + report["time_s"], rel=1e-12
    )
    # the raw plan of the same seed is the OMPL path the post-processing started from
    _, raw = solve(s, parts, world_seed + 1, smoothing=False)
    assert "smoothing" not in raw.extras
    assert raw.duration_s == pytest.approx(report["raw_duration_s"], rel=1e-12)
    assert raw.path_length_m == pytest.approx(report["raw_length_m"], rel=1e-12)


def test_same_seed_same_plan_bit_for_bit(clutter):
    base, parts = clutter
    s = with_clutter_seed(base, 4)
    kp, first = solve(s, parts, 5)
    again = kp.solve(s.start.position_m, s.start.velocity_mps, s.goal, seed=5)  # warm caches
    _, fresh = solve(s, parts, 5)
    for other in (again, fresh):
        assert other.extras["smoothing"]["status"] == "smoothed"
        np.testing.assert_array_equal(other.states, first.states)
        np.testing.assert_array_equal(other.controls_N, first.controls_N)
        np.testing.assert_array_equal(other.durations_s, first.durations_s)


def test_the_edge_checker_decides_as_the_planners_revalidation(clutter):
    base, parts = clutter
    kp = build_global_planner(with_clutter_seed(base, 3), parts)
    b = kp.bounds
    checker = EdgeChecker(
        kp.collision, 2, kp.z_plane_m, b.mass_kg, kp.step_s * (1 + 1e-9), kp.accel_norm_mps2
    )
    rng = np.random.default_rng(0)
    verdicts = []
    for _ in range(150):
        x0 = np.concatenate([rng.uniform(-1.3, 1.3, 2), rng.uniform(-0.12, 0.12, 2)])
        f = rng.uniform(-b.force_bound_N, b.force_bound_N, 2)
        T = float(rng.uniform(0.5, 8.0))

        def at(t, x0=x0, f=f):
            x = propagate(x0, f, b.mass_kg, t)
            return (x[0], x[1], kp.z_plane_m), float(np.linalg.norm(x[2:]))

        exact = is_motion_free(kp.collision, at, T, kp.step_s * (1 + 1e-9), kp.accel_norm_mps2)
        assert checker.edge_is_free(x0, f, T) == exact
        verdicts.append(exact)
    assert 20 < sum(verdicts) < 130  # both answers were exercised


def thin_wall_checker(period_s: float) -> EdgeChecker:
    # as tests/collision/test_edge_tunnelling.py: a 2 cm cube, a 1 mm wall at x = 0.5
    from rattle6d.collision import CollisionWorld, robot_volume

    wall = BoxObstacle(center_m=(0.5, 0.0, 0.0), rpy_rad=(0.0, 0.0, 0.0), size_m=(0.001, 4, 4))
    parts = (Part("cube", coal.Box(0.02, 0.02, 0.02), np.eye(4)),)
    world = World(keep_in=(AlignedBox((-5, -5, -5), (5, 5, 5)),), obstacles=(wall,))
    cw = CollisionWorld(
        world, robot_volume(parts, "iss", "fixed"), AlignedBox((-2, -2, -1), (2, 2, 1)), parts
    )
    return EdgeChecker(cw, 3, 0.0, 1.0, period_s, 0.0)


def test_the_edge_checker_does_not_tunnel_even_with_a_warm_ball_cache():
    checker = thin_wall_checker(0.55)  # 0.11 m between samples at 0.2 m/s; robot 2 cm
    v = np.array([0.0, 0.0, 0.0, 0.2, 0.0, 0.0])
    along = np.array([0.3, -1.0, 0.0, 0.0, 0.2, 0.0])
    assert checker.edge_is_free(along, np.zeros(3), 10.0)  # parallel: free, fills the cache
    p, _ = checker.samples(v[None], np.zeros((1, 3)), np.array([8 * 0.55]))
    assert np.all(np.abs(p[:, 0] - 0.5) > 0.0105)  # every sample misses the wall
    assert not checker.edge_is_free(v, np.zeros(3), 8 * 0.55)
    assert not checker.chain_is_free(np.vstack([v, v]), np.zeros((1, 3)), np.array([4.4]))


def test_a_shortcut_never_cuts_through_a_thin_wall():
    # 1 mm wall at x = 0 from y = -1.0 to 0.6; the only way round is through y > 0.6
    wall = BoxObstacle(center_m=(0.0, -0.2, 0.0), rpy_rad=(0.0, 0.0, 0.0), size_m=(0.001, 1.6, 2.0))
    world = World(keep_in=(AlignedBox((-1.2, -1.2, -1.0), (1.2, 1.2, 1.0)),), obstacles=(wall,))
    cube = Part("cube", coal.Box(0.02, 0.02, 0.02), np.eye(4))
    kp = KinoPlanner(
        world, (cube,), "granite", Limits(force_body_N=(0.4, 0.4, 0.4)), PlannerSettings(), 16.0
    )
    b = kp.bounds
    assert kp.step_m == pytest.approx(0.015)  # resolution tied to the tiny robot
    corners = [(-0.5, -0.5), (-0.3, 0.9), (0.3, 0.9), (0.5, -0.5)]
    vertices = tuple(np.array([x, y, 0.0, 0.0]) for x, y in corners)
    steers = tuple(
        steer(a, c, b.accel_bound_mps2, b.max_speed_mps, b.mass_kg)
        for a, c in itertools.pairwise(vertices)
    )
    template = GlobalPlan(PlanStatus.SOLVED, "solved", "rrt", 1, 0.0, b.mass_kg, b.force_bound_N)
    raw = chain_plan(template, Chain(vertices, steers))
    straight = steer(vertices[0], vertices[-1], b.accel_bound_mps2, b.max_speed_mps, b.mass_kg)
    checker = EdgeChecker(kp.collision, 2, 0.0, b.mass_kg, kp.step_s, kp.accel_norm_mps2)
    assert not checker.chain_is_free(straight.states, straight.forces_N, straight.durations_s)
    plan, report = smooth_plan(raw, (0.5, -0.5), kp, math.inf)
    assert report.status is SmoothingStatus.SMOOTHED
    assert report.length_m < 0.9 * report.raw_length_m  # it did cut the detour short
    # independent dense check: bare cube against the wall with Coal, every 1 mm of travel
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    wall_tf = coal.Transform3s(np.eye(3), np.array(wall.center_m))
    crossings = 0
    for x0, f, T in zip(plan.states[:-1], plan.controls_N, plan.durations_s, strict=True):
        n = max(2, math.ceil((np.linalg.norm(x0[2:]) + 0.02 * T) * T / 0.001) + 1)
        for t in np.linspace(0.0, T, n):
            p = x0[:2] + x0[2:] * t + 0.5 * f / b.mass_kg * t * t
            res.clear()
            d = coal.distance(
                cube.geometry,
                coal.Transform3s(np.eye(3), np.array([p[0], p[1], 0.0])),
                coal.Box(*wall.size_m),
                wall_tf,
                req,
                res,
            )
            assert d >= kp.settings.inflation_margin_m - 1e-6, (p, d)
        end = x0[:2] + x0[2:] * T + 0.5 * f / b.mass_kg * T * T
        if np.sign(end[0]) != np.sign(x0[0]):
            crossings += 1
            assert max(end[1], x0[1]) > 0.6  # crossed x = 0 past the wall's tip
    assert crossings >= 1


def test_the_time_shortcuts_stop_on_the_deadline_with_a_valid_chain(clutter):
    base, parts = clutter
    s = with_clutter_seed(base, 2)
    kp, plan = solve(s, parts, 3, time_shortcut_iterations=0)  # the corner-stop polyline
    b = kp.bounds
    checker = EdgeChecker(
        kp.collision, 2, kp.z_plane_m, b.mass_kg, kp.step_s * (1 + 1e-9), kp.accel_norm_mps2
    )
    calls = []

    def expired():  # the planning deadline falls after 12 iterations
        calls.append(1)
        return len(calls) > 12

    out, accepted, hit = shortcut_times(
        Edges(plan.states, plan.controls_N, plan.durations_s),
        lambda x0, x1: steer(x0, x1, b.accel_bound_mps2, b.max_speed_mps, b.mass_kg),
        lambda x0, x1: 0.0,
        checker,
        b.mass_kg,
        100,
        3,
        expired,
    )
    assert hit and 0 < accepted and out.duration_s < plan.duration_s
    cut = dataclasses.replace(
        plan, states=out.states, controls_N=out.forces_N, durations_s=out.durations_s
    )
    independent_check(cut, s, parts)


def test_an_expired_deadline_keeps_the_raw_plan(clutter):
    base, parts = clutter
    s = with_clutter_seed(base, 0)
    kp, raw = solve(s, parts, 1, smoothing=False)
    plan, report = smooth_plan(raw, s.goal.position_m, kp, deadline_s=0.0)
    assert plan is None and report.status is SmoothingStatus.TIME_LIMIT
    assert report.length_m == report.raw_length_m


def test_settings_are_parsed_and_checked(tmp_path):
    text = (SCENARIOS / "granite_short.toml").read_text()
    ok = text.replace(
        "[global_planner]\n", "[global_planner]\nsmoothing = false\ntime_shortcut_iterations = 5\n"
    )
    (tmp_path / "ok.toml").write_text(ok)
    planner = load_scenario(tmp_path / "ok.toml").global_planner
    assert planner.smoothing is False and planner.time_shortcut_iterations == 5
    assert PlannerSettings().smoothing and PlannerSettings().shortcut_passes == 2
    bad = text.replace("[global_planner]\n", "[global_planner]\nshortcut_spacing_m = 0\n")
    (tmp_path / "bad.toml").write_text(bad)
    with pytest.raises(ScenarioError, match="shortcut_spacing_m"):
        load_scenario(tmp_path / "bad.toml")
