"""Built local planners reused in a process: a run on a reused planner is the run on a fresh one."""

from __future__ import annotations

import json

import numpy as np
import pytest

import rattle6d
from rattle6d.loop.components import build_components, build_local_planner
from rattle6d.loop.solver_cache import LOCAL_PLANNERS, RUNTIME_FIELDS, planner_key
from rattle6d.scenario import load_scenario

BASE = ["run.time_limit_s=6"]
#: Differs from BASE only in fields the planner reads per plan (gamma, replan period, budget).
RUNTIME = [
    *BASE,
    "local_planner.gamma.gamma0=60",
    "local_planner.replan_period_s=4.5",
    "local_planner.time_budget_fraction=0.8",
]
WALL = ("wall_time_s", "setup_s", "loop_s", "real_time_factor", "real_time_factor_with_setup")


def fingerprint(result) -> tuple[str, dict[str, bytes]]:
    summary = {k: v for k, v in result.summary.items() if k not in (*WALL, "local_plan_ms")}
    summary.pop("nmpc_ms")
    log = result.run_log()
    arrays = {k: np.asarray(getattr(log, k)).tobytes() for k in ("x_true", "u_cmd", "theta_std")}
    return json.dumps(summary, sort_keys=True), arrays


@pytest.fixture
def cache():
    LOCAL_PLANNERS.clear()
    LOCAL_PLANNERS.configure(4)
    try:
        yield LOCAL_PLANNERS
    finally:
        LOCAL_PLANNERS.configure(0)
        LOCAL_PLANNERS.clear()


def test_the_cache_is_off_unless_a_process_turns_it_on():
    assert not LOCAL_PLANNERS.enabled
    s = load_scenario("granite_short", BASE)
    c = build_components(s)
    a = build_local_planner(s, c.robot, c.global_planner)
    b = build_local_planner(s, c.robot, c.global_planner)
    assert a.nlps is not b.nlps and len(LOCAL_PLANNERS) == 0


def test_a_reused_planner_runs_bit_for_bit_like_a_fresh_one(cache):
    fresh = rattle6d.run(load_scenario("granite_short", RUNTIME), seed=2)  # miss: built
    assert (cache.stats.misses, cache.stats.hits) == (1, 0)
    first = rattle6d.run(load_scenario("granite_short", BASE), seed=2)  # hit
    reused = rattle6d.run(load_scenario("granite_short", RUNTIME), seed=2)  # hit
    assert (cache.stats.misses, cache.stats.hits) == (1, 2) and len(cache) == 1
    assert reused.summary["setup_s"] < fresh.summary["setup_s"]
    assert fingerprint(reused) == fingerprint(fresh)
    assert fingerprint(first) != fingerprint(fresh)  # the per-plan fields did take effect
    cache.configure(0)
    alone = rattle6d.run(load_scenario("granite_short", BASE), seed=2)  # no cache at all
    assert fingerprint(first) == fingerprint(alone)


def test_a_hit_holds_the_runs_own_settings_and_shares_only_the_built_solvers(cache):
    a_s = load_scenario("granite_short", BASE)
    b_s = load_scenario("granite_short", RUNTIME)
    c = build_components(a_s)
    a = build_local_planner(a_s, c.robot, c.global_planner)
    b = build_local_planner(b_s, c.robot, c.global_planner)
    assert b.settings is b_s.local_planner and b.limits is b_s.limits
    assert a.settings is a_s.local_planner and b.nlps is a.nlps and a is not b
    assert b.settings.time_budget_s == pytest.approx(0.8 * 4.5)
    a.plan(c.simulator.state, c.simulator.state, np.array([25.0, 0.0, -0.05, 0.75]), np.eye(4), 0)
    assert a._previous is not None and b._previous is None  # a plan stays with its planner


@pytest.mark.parametrize(
    ("override", "same"),
    [
        ("local_planner.gamma.gamma0=3", True),
        ("local_planner.replan_period_s=9.0", True),
        ("local_planner.dt_s=0.25", False),
        ("local_planner.criterion=D", False),
        ("limits.force_body_N=[0.3, 0.4, 0.4]", False),
        ("simulator.sensors.velocity_noise_std_mps=0.002", False),
    ],
)
def test_the_key_holds_what_the_built_functions_are_made_of(override, same):
    from rattle6d.loop.components import filter_noise

    def key(s):
        noise = filter_noise(s.simulator, s.limits, s.mode)
        return planner_key(s.local_planner, s.mode, s.limits, noise.twist_std, ())

    base, other = load_scenario("granite_short"), load_scenario("granite_short", [override])
    assert (key(base) == key(other)) is same
    assert set(RUNTIME_FIELDS) == {"gamma", "replan_period_s", "time_budget_fraction"}
