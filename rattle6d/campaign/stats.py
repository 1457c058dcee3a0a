r"""Per-cell summary of a campaign: means with bootstrap 95 % intervals, changes vs a reference.

Each group (scenario x cell x mode) gets, over its runs with a summary, the mean
of the final variance and absolute error of every estimated parameter (paper
Table "hardware"), of the time to goal and of the fuel, with a percentile
bootstrap interval (runs resampled with replacement). A group with a reference
(the same cell's nominal runs, or the cell named by ``compare_to``) also gets the
% change of each mean, ``100 (mean - mean_ref) / mean_ref``, computed exactly as
``rattle6d compare``'s table (:func:`rattle6d.viz.comparison.percent_change` of
:func:`~rattle6d.viz.comparison.mean_of_finite`), with a paired bootstrap
interval: seeds are resampled, and both groups' runs of a drawn seed go in.
Resampling uses a fixed seed, so the same rows give the same summary.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from rattle6d.campaign.plan import CampaignPlan, RunTask
from rattle6d.campaign.rows import RunStatus
from rattle6d.campaign.spec import Mode

#: Bootstrap resamples per interval.
RESAMPLES = 2000
#: Coverage of the intervals.
CONFIDENCE = 0.95


def metric_names(rows: Sequence[dict[str, Any]]) -> list[str]:
    """``variance/<p>`` and ``error/<p>`` per estimated parameter, time to goal, fuel."""
    params: list[str] = []
    for row in rows:
        params += [
            k.removeprefix("theta_std.")
            for k in row
            if k.startswith("theta_std.") and k.removeprefix("theta_std.") not in params
        ]
    return [
        *(f"variance/{p}" for p in params),
        *(f"error/{p}" for p in params),
        "time_to_goal_s",
        "fuel_Ns",
    ]


def metric_value(row: dict[str, Any] | None, metric: str) -> float:
    """One run's value of a metric (NaN when it has none, e.g. the goal not reached)."""
    if row is None or RunStatus(row["status"]).failed:
        return math.nan
    kind, _, param = metric.partition("/")
    if kind == "variance":
        std = _number(row.get(f"theta_std.{param}"))
        return std * std
    if kind == "error":
        return abs(_number(row.get(f"theta_est.{param}")) - _number(row.get(f"theta_true.{param}")))
    return _number(row.get(metric))


def _number(v: Any) -> float:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else math.nan


def bootstrap_mean(values: np.ndarray, rng: np.random.Generator, resamples: int) -> list[float]:
    """Percentile interval of the mean of the finite values (NaNs when there are none)."""
    finite = values[np.isfinite(values)]
    if not finite.size:
        return [math.nan, math.nan]
    means = finite[rng.integers(0, finite.size, (resamples, finite.size))].mean(axis=1)
    return _interval(means)


def bootstrap_change(
    values: np.ndarray, reference: np.ndarray, rng: np.random.Generator, resamples: int
) -> list[float]:
    """Paired percentile interval of ``100 (mean - mean_ref) / mean_ref`` over seeds.

    Args:
        values: Per seed (NaN: no value).
        reference: The reference group's value for the same seeds.
        rng: Random generator of the resampling.
        resamples: Resamples drawn.
    """
    n = values.size
    if not n:
        return [math.nan, math.nan]
    draws = rng.integers(0, n, (resamples, n))
    mean, base = _row_means(values[draws]), _row_means(reference[draws])
    with np.errstate(divide="ignore", invalid="ignore"):
        changes = np.where(base != 0.0, 100.0 * (mean - base) / base, np.nan)
    return _interval(changes)


def _row_means(v: np.ndarray) -> np.ndarray:
    """Mean of the finite entries of each row (NaN for a row without any)."""
    finite = np.isfinite(v)
    count = finite.sum(axis=1)
    total = np.where(finite, v, 0.0).sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(count > 0, total / count, np.nan)


def _interval(stats: np.ndarray) -> list[float]:
    finite = stats[np.isfinite(stats)]
    if finite.size < 0.5 * stats.size:  # most resamples undefined: no honest interval
        return [math.nan, math.nan]
    tail = 100 * (1 - CONFIDENCE) / 2
    lo, hi = np.percentile(finite, [tail, 100 - tail])
    return [float(lo), float(hi)]


def summarize_campaign(
    plan: CampaignPlan,
    rows: Sequence[dict[str, Any]],
    resamples: int = RESAMPLES,
    seed: int = 0,
) -> dict[str, Any]:
    """The campaign's ``summary.json``: one entry per scenario x cell x mode.

    Args:
        plan: The campaign.
        rows: Its rows (runs without a row count as missing).
        resamples: Bootstrap resamples per interval.
        seed: Seed of the resampling.
    """
    from rattle6d.viz.comparison import mean_of_finite, percent_change

    by_id = {r["run_id"]: r for r in rows}
    metrics = metric_names(rows)
    groups: dict[tuple[str, int, Mode], list[RunTask]] = {}
    for task in plan.tasks:
        groups.setdefault((task.scenario, task.cell, task.mode), []).append(task)
    seeds = list(plan.spec.seeds)

    def per_seed(key, metric) -> np.ndarray:
        runs = {t.seed: by_id.get(t.run_id) for t in groups.get(key, [])}
        return np.array([metric_value(runs.get(s), metric) for s in seeds], dtype=float)

    out = []
    for gi, ((ref, cell_index, mode), tasks) in enumerate(groups.items()):
        cell = plan.cells[cell_index]
        recorded = [by_id[t.run_id] for t in tasks if t.run_id in by_id]
        statuses = [RunStatus(r["status"]) for r in recorded]
        reference = _reference(plan, (ref, cell_index, mode), groups)
        entry: dict[str, Any] = {
            "scenario": plan.scenario_names.get(ref, ref),
            "scenario_ref": ref,
            "cell": cell_index,
            "label": cell.label,
            "settings": {k: v for k, v in cell.settings},
            "mode": mode.value,
            "runs": len(tasks),
            "recorded": len(recorded),
            "failed": sum(s.failed for s in statuses),
            "reached": sum(s is RunStatus.REACHED for s in statuses),
            "metrics": {},
            "compared_to": None,
            "change_pct": {},
        }
        if reference is not None:
            entry["compared_to"] = {"cell": reference[1], "mode": reference[2].value}
        for mi, metric in enumerate(metrics):
            values = per_seed((ref, cell_index, mode), metric)
            rng = np.random.default_rng([seed, gi, mi])
            entry["metrics"][metric] = {
                "mean": mean_of_finite(values),
                "ci95": bootstrap_mean(values, rng, resamples),
                "n": int(np.isfinite(values).sum()),
            }
            if reference is not None:
                base = per_seed(reference, metric)
                pairs = int((np.isfinite(values) & np.isfinite(base)).sum())
                entry["change_pct"][metric] = {
                    "value": percent_change(mean_of_finite(values), mean_of_finite(base)),
                    "ci95": bootstrap_change(values, base, rng, resamples),
                    "pairs": pairs,
                }
        out.append(entry)
    return {
        "campaign": plan.spec.name,
        "runs": len(plan.tasks),
        "recorded": sum(t.run_id in by_id for t in plan.tasks),
        "failed": sum(
            RunStatus(by_id[t.run_id]["status"]).failed for t in plan.tasks if t.run_id in by_id
        ),
        "seeds": seeds,
        "bootstrap": {"resamples": resamples, "confidence": CONFIDENCE, "seed": seed},
        "groups": out,
    }


def _reference(plan: CampaignPlan, key, groups) -> tuple | None:
    """The group a group is compared with (``None``: none, or itself)."""
    ref, cell_index, mode = key
    target = plan.spec.compare_to
    if target is Mode.NOMINAL:
        other = (ref, cell_index, Mode.NOMINAL)
        return other if mode is not Mode.NOMINAL and other in groups else None
    if isinstance(target, tuple):
        cell = plan.reference_cell(plan.cells[cell_index])
        if cell is not None and cell.index != cell_index:
            other = (ref, cell.index, mode)
            return other if other in groups else None
    return None
