"""Random ISS routes: modules of NASA's keep-in boxes, seeded routes, route scenarios."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import rattle6d
from rattle6d.collision.reachability import balls_join
from rattle6d.dynamics.state import rotation_from_quat_xyzw
from rattle6d.exceptions import ScenarioError
from rattle6d.loop.components import build_global_planner
from rattle6d.world.geometry import BoxObstacle
from rattle6d.world.iss_modules import (
    ISS_MODULE_ORIGINS_M,
    iss_modules,
    module_adjacency,
    module_path,
    modules_at,
    shipped_keep_in,
)
from rattle6d.world.routes import random_routes, route_scenario

SEED = 7


@pytest.fixture(scope="module")
def base():
    return rattle6d.load_scenario("iss_jpm_cargo")


@pytest.fixture(scope="module")
def routes(base):
    return random_routes(6, SEED, base)


def test_every_keep_in_box_belongs_to_the_module_holding_its_origin():
    boxes = shipped_keep_in()
    modules = iss_modules()
    assert sorted(i for m in modules.values() for i in m.box_indices) == list(range(len(boxes)))
    for name in modules:
        # each NASA module origin lies in its own module's boxes
        assert name in modules_at(modules, ISS_MODULE_ORIGINS_M[name])
    assert 6 in modules["jpm"].box_indices  # NASA's JPM box (see the zone-file test)
    assert modules["us_lab"].bounds.size_m[0] > 8.0  # the Lab is ~8.5 m long
    for i in modules["jpm"].box_indices:  # the JPM runs along -y from the Node 2 hatch
        assert boxes[i].max_m[1] <= ISS_MODULE_ORIGINS_M["node_2"][1]


def test_modules_join_as_on_the_station():
    nxt = {k: set(v) for k, v in module_adjacency(iss_modules()).items()}
    assert nxt["node_2"] == {"us_lab", "jpm", "eu_lab"}
    assert nxt["node_1"] == {"us_lab", "node_3"}
    assert nxt["jpm"] == {"node_2"} and nxt["eu_lab"] == {"node_2"}
    assert nxt["cupola"] == {"node_3"}
    modules = iss_modules()
    assert module_path(modules, "jpm", "eu_lab") == ("jpm", "node_2", "eu_lab")
    assert module_path(modules, "cupola", "jpm") == (
        "cupola",
        "node_3",
        "node_1",
        "us_lab",
        "node_2",
        "jpm",
    )
    with pytest.raises(ScenarioError, match="module must be one of"):
        module_path(modules, "jpm", "airlock")


def test_routes_are_reproducible_and_prefix_stable(base, routes):
    assert random_routes(6, SEED, base) == routes
    assert random_routes(3, SEED, base) == routes[:3]  # route i does not depend on n
    other = random_routes(3, SEED + 1, base)
    assert [r.start_position_m for r in other] != [r.start_position_m for r in routes[:3]]


def test_endpoints_are_in_different_modules_and_free_for_the_robot_volume(base, routes):
    modules = iss_modules()
    pairs = {(r.start_module, r.goal_module) for r in routes}
    assert len(pairs) == len(routes)  # the pairs cycle: 12 ordered pairs, no repeat in 6
    for r in routes:
        at_start, at_goal = (
            modules_at(modules, r.start_position_m),
            modules_at(modules, r.goal_position_m),
        )
        assert r.start_module in at_start and r.goal_module in at_goal
        assert not set(at_start) & set(at_goal)
        assert r.distance_m >= 1.0
        assert r.modules[0] == r.start_module and r.modules[-1] == r.goal_module
        s = route_scenario(base, r)
        kp = build_global_planner(s)
        assert kp.state_error(r.start_position_m, (0.0, 0.0, 0.0)) is None
        assert kp.state_error(r.goal_position_m, (0.0, 0.0, 0.0)) is None
        # independent of the planner's bounding box: the exact parts, grown by the margin
        margin = s.global_planner.inflation_margin_m
        for p, q in (
            (r.start_position_m, r.start_attitude_quat_xyzw),
            (r.goal_position_m, r.goal_attitude_quat_xyzw),
        ):
            assert math.isclose(float(np.linalg.norm(q)), 1.0)
            assert q[0] == q[1] == 0.0  # yaw90: about the ISS z axis
            assert kp.collision.parts_distance_m(p, rotation_from_quat_xyzw(q)) > margin


def test_uniform_attitudes_are_unit_quaternions_free_at_both_ends(base):
    for r in random_routes(2, SEED, base, attitudes="uniform"):
        kp = build_global_planner(route_scenario(base, r))
        margin = kp.settings.inflation_margin_m
        for p, q in (
            (r.start_position_m, r.start_attitude_quat_xyzw),
            (r.goal_position_m, r.goal_attitude_quat_xyzw),
        ):
            assert math.isclose(float(np.linalg.norm(q)), 1.0)
            assert kp.collision.parts_distance_m(p, rotation_from_quat_xyzw(q)) > margin


def test_a_route_survives_its_json_form(routes):
    r = routes[1]
    d = r.to_dict()
    assert d["name"] == r.name and d["distance_m"] == r.distance_m
    fields = {k: tuple(v) if isinstance(v, list) else v for k, v in d.items()}
    del fields["name"], fields["distance_m"]
    assert type(r)(**fields) == r


def test_route_scenario_keeps_the_base_and_passes_the_scenario_checks(base, routes):
    r = routes[0]
    s = route_scenario(base, r)
    assert s.start.position_m == r.start_position_m
    assert s.start.attitude_quat_xyzw == r.start_attitude_quat_xyzw
    assert s.goal.position_m == r.goal_position_m
    assert s.goal.tolerance_m == base.goal.tolerance_m
    gp = s.global_planner
    assert (gp.bounds_min_m, gp.bounds_max_m) == (r.bounds_min_m, r.bounds_max_m)
    for p in (r.start_position_m, r.goal_position_m):
        assert all(a <= x <= b for a, x, b in zip(gp.bounds_min_m, p, gp.bounds_max_m, strict=True))
    assert dataclasses.replace(gp, bounds_min_m=None, bounds_max_m=None) == dataclasses.replace(
        base.global_planner, bounds_min_m=None, bounds_max_m=None
    )
    for key in ("robot", "world", "limits", "local_planner", "controller", "estimator", "run"):
        assert getattr(s, key) == getattr(base, key)
    # the checks of a loaded file run on it: a goal in a keep-out box is refused
    keep_out = base.world.keep_out[2]
    bad = dataclasses.replace(r, goal_position_m=keep_out.center_m)
    with pytest.raises(ScenarioError, match=r"goal\.position_m must be free"):
        route_scenario(base, bad)
    # ... and a start outside the planner bounds
    far = dataclasses.replace(
        r,
        bounds_min_m=(r.bounds_min_m[0] + 20.0, *r.bounds_min_m[1:]),
        bounds_max_m=(r.bounds_max_m[0] + 20.0, *r.bounds_max_m[1:]),
    )
    with pytest.raises(ScenarioError, match=r"start\.position_m must lie inside global_planner"):
        route_scenario(base, far)


def test_a_blocked_hatch_cuts_the_route(base):
    (r,) = random_routes(1, SEED, base, pairs=[("jpm", "node_2")])
    assert r.start_position_m[1] < -1.7 < r.goal_position_m[1]
    s = route_scenario(base, r)
    kp = build_global_planner(s)
    assert balls_join(kp.collision, r.start_position_m, r.goal_position_m)
    # a 0.4 m plate across the Node 2 port vestibule, wider than its keep-in boxes: the
    # plane y = -1.7 then holds no free CM0 position, and every path must cross it
    hatch = BoxObstacle(center_m=(10.94, -1.7, 4.85), rpy_rad=(0.0, 0.0, 0.0), size_m=(2, 0.4, 2))
    blocked = build_global_planner(s, extra_obstacles=[hatch])
    lo, hi = r.bounds_min_m, r.bounds_max_m
    for x in np.arange(lo[0], hi[0], 0.05):
        for z in np.arange(lo[2], hi[2], 0.05):
            assert blocked.collision.distance_m(x, -1.7, z) <= 0.0
    assert not balls_join(blocked.collision, r.start_position_m, r.goal_position_m, cell_m=0.1)


def test_bad_arguments_are_refused(base):
    with pytest.raises(ScenarioError, match="two different modules"):
        random_routes(1, 0, base, pairs=[("jpm", "jpm")])
    with pytest.raises(ScenarioError, match="two different modules"):
        random_routes(1, 0, base, modules=("jpm", "airlock"))
    with pytest.raises(ScenarioError, match="attitudes"):
        random_routes(1, 0, base, attitudes="tumbling")  # type: ignore[arg-type]
    with pytest.raises(ScenarioError, match="iss scenario"):
        random_routes(1, 0, "granite_payload")


def test_a_short_generated_route_reaches_the_goal():
    """A whole run (the info-aware loop) through the Node 2 / JPM hatch."""
    base = rattle6d.load_scenario("iss_jpm_cargo", overrides=["run.time_limit_s=120"])
    (r,) = random_routes(1, 10, base, pairs=[("node_2", "jpm")], max_distance_m=3.5)
    origin_y = ISS_MODULE_ORIGINS_M["jpm"][1]  # the JPM's hatch
    assert r.goal_position_m[1] < origin_y - 1.0 and r.start_position_m[1] > origin_y + 1.0
    res = rattle6d.run(route_scenario(base, r), seed=0)
    s = res.summary
    assert s["status"] == "reached", (r.name, s["status"], s["events"][-3:])
    final = np.asarray(res.outcome.trace.x_true[-1][:3])
    assert np.linalg.norm(final - r.goal_position_m) <= base.goal.tolerance_m
    assert s["min_clearance_m"] > 0.0
