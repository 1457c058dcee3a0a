"""Campaign summary: the compare table's numbers, bootstrap intervals checked against theory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rattle6d.campaign import CampaignSpec, Mode, plan_campaign
from rattle6d.campaign.rows import RunStatus, campaign_keys, failed_row, summary_row
from rattle6d.campaign.stats import bootstrap_change, bootstrap_mean, summarize_campaign
from rattle6d.cli.compare import comparison_table

SEEDS = tuple(range(6))


def summary(seed: int, scale: float, reached: bool = True) -> dict:
    rng = np.random.default_rng(seed)
    std = float(0.2 + 0.05 * rng.random())
    return {
        "scenario": "granite_short",
        "seed": seed,
        "status": "reached" if reached else "timeout",
        "overrides": [],
        "reached_goal": reached,
        "time_to_goal_s": float(10 + rng.random()) * scale if reached else None,
        "fuel_Ns": float(2 + rng.random()) * scale,
        "theta_true": {"m": 30.0, "Izz": 0.6},
        "theta_est": {"m": 30.0 + std * scale, "Izz": 0.6 - 0.01 * scale},
        "theta_std": {"m": std * math.sqrt(scale), "Izz": 0.01 * math.sqrt(scale)},
    }


@pytest.fixture(scope="module")
def plan():
    spec = CampaignSpec("stats", ("granite_short",), SEEDS, (Mode.INFO, Mode.NOMINAL))
    return plan_campaign(spec, check=False)


def rows_of(plan, info_scale=0.5, fail_seed=None, timeout_seed=None):
    rows, info, nominal = [], [], []
    for t in plan.tasks:
        if t.mode is Mode.INFO and t.seed == fail_seed:
            rows.append({**campaign_keys(plan, t), **failed_row(t, RunStatus.FAILED, "boom", None)})
            continue
        scale = info_scale if t.mode is Mode.INFO else 1.0
        s = summary(t.seed, scale, reached=not (t.mode is Mode.NOMINAL and t.seed == timeout_seed))
        (info if t.mode is Mode.INFO else nominal).append(s)
        rows.append({**campaign_keys(plan, t), **summary_row(t, s)})
    return rows, info, nominal


def test_changes_are_the_compare_tables_numbers(plan):
    rows, info, nominal = rows_of(plan, info_scale=0.7, fail_seed=2, timeout_seed=4)
    out = summarize_campaign(plan, rows, resamples=200)
    table = comparison_table(info, nominal)
    (group,) = [g for g in out["groups"] if g["mode"] == "info"]
    assert group["runs"] == 6 and group["recorded"] == 6 and group["failed"] == 1
    assert group["reached"] == 5 and out["failed"] == 1
    for name, row in table["parameters"].items():
        assert group["change_pct"][f"variance/{name}"]["value"] == row["variance_change_pct"]
        assert group["change_pct"][f"error/{name}"]["value"] == row["error_change_pct"]
        assert group["metrics"][f"error/{name}"]["mean"] == row["error_info"]
    for key in ("time_to_goal_s", "fuel_Ns"):
        assert group["change_pct"][key]["value"] == table[key]["change_pct"]
        assert group["metrics"][key]["mean"] == table[key]["info"]
    assert group["change_pct"]["time_to_goal_s"]["pairs"] == 4  # seed 2 failed, 4 timed out
    (base,) = [g for g in out["groups"] if g["mode"] == "nominal"]
    assert base["change_pct"] == {} and base["compared_to"] is None


def test_an_exact_scaling_gives_a_point_interval(plan):
    rows, _, _ = rows_of(plan, info_scale=0.5)
    out = summarize_campaign(plan, rows, resamples=300)
    (group,) = [g for g in out["groups"] if g["mode"] == "info"]
    for metric in ("variance/m", "variance/Izz", "time_to_goal_s", "fuel_Ns"):
        change = group["change_pct"][metric]
        assert change["value"] == pytest.approx(-50.0, abs=1e-9)
        assert change["ci95"] == pytest.approx([-50.0, -50.0], abs=1e-9)
    assert summarize_campaign(plan, rows, resamples=300) == out  # fixed resampling seed


def test_the_interval_of_a_mean_matches_the_normal_theory():
    rng = np.random.default_rng(1)
    n, sigma = 400, 2.0
    values = rng.normal(5.0, sigma, n)
    lo, hi = bootstrap_mean(values, np.random.default_rng(2), 4000)
    half = 1.959964 * values.std(ddof=1) / math.sqrt(n)
    assert lo == pytest.approx(values.mean() - half, rel=0.01)
    assert hi == pytest.approx(values.mean() + half, rel=0.01)
    assert bootstrap_mean(np.full(3, np.nan), rng, 10) == [pytest.approx(np.nan, nan_ok=True)] * 2


def test_pairing_removes_the_spread_shared_by_both_groups():
    rng = np.random.default_rng(3)
    shared = rng.lognormal(0.0, 1.0, 30)  # seed-to-seed spread, common to both modes
    info = shared * (0.8 + 0.01 * rng.standard_normal(30))
    lo, hi = bootstrap_change(info, shared, np.random.default_rng(4), 2000)
    point = 100 * (info.mean() / shared.mean() - 1)
    assert lo < point < hi and hi - lo < 2  # about -20 %, though values spread over 10x
    assert point == pytest.approx(-20, abs=1)
    unpaired = np.random.default_rng(5).permutation(shared)  # same values, seeds shuffled
    lo2, hi2 = bootstrap_change(info, unpaired, np.random.default_rng(4), 2000)
    assert hi2 - lo2 > 10 * (hi - lo)
