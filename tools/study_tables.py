"""Figures and tables of the information study (``tools/study_information.py``).

Per run: the final variance of each parameter, the weighted trace of the final
covariance (the planner's own A-criterion weights, paper eq. (9): ``sum_p w_p
sigma_p^2 / sigma0_p^2`` with the scenario's ``info_weights`` and prior std), the
absolute error, time to goal, fuel, time and fuel until every parameter's std
stays below its precision target, the final NEES and the gated-out share.
Per cell: means (medians for the time to precision, which is infinite for a run
that never gets there) and their change against a reference cell run on the
same seeds, with paired percentile-bootstrap 95 % intervals (seeds resampled).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from scipy.stats import chi2

RESAMPLES = 2000
CONFIDENCE = 0.95

Row = dict[str, Any]


def _num(v: Any) -> float:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else math.nan


def params_of(rows: Sequence[Row]) -> list[str]:
    """The estimated parameters recorded in the rows, in their column order."""
    names: list[str] = []
    for row in rows:
        for key in row:
            if key.startswith("theta_std.") and (p := key.removeprefix("theta_std.")) not in names:
                names.append(p)
    return names


def ok(row: Row | None) -> bool:
    """A run that ended with a summary (reached, timed out or collided: not failed)."""
    return row is not None and row.get("status") not in ("failed", "crashed")


def variance(p: str) -> Callable[[Row], float]:
    return lambda r: _num(r.get(f"theta_std.{p}")) ** 2


def error(p: str) -> Callable[[Row], float]:
    return lambda r: abs(_num(r.get(f"theta_est.{p}")) - _num(r.get(f"theta_true.{p}")))


def weighted_trace(weights: dict[str, float], prior_std: dict[str, float]):
    """``sum_p w_p sigma_p^2 / sigma0_p^2`` over the weighted parameters."""

    def value(r: Row) -> float:
        return sum(
            w * (_num(r.get(f"theta_std.{p}")) / prior_std[p]) ** 2
            for p, w in weights.items()
            if w > 0
        )

    return value


def relative_error(params: Sequence[str]):
    """Mean over the parameters of |error| / precision scale (the target std / fraction)."""

    def value(r: Row) -> float:
        errs = [
            error(p)(r) / _num(r.get(f"precision_target_std.{p}"))
            for p in params
            if _num(r.get(f"precision_target_std.{p}")) > 0
        ]
        return float(np.mean(errs)) if errs else math.nan

    return value


def time_to_precision(r: Row) -> float:
    """Time until every parameter's std stays below its target (inf: never)."""
    t = _num(r.get("time_to_precision_all_s"))
    return math.inf if math.isnan(t) else t


def fuel_to_precision(r: Row) -> float:
    f = _num(r.get("fuel_to_precision_Ns"))
    return math.inf if math.isnan(f) else f


def gated_share(rows: Sequence[Row]) -> float:
    """Pooled share of measurements the innovation gate rejected."""
    rej = sum(_num(r.get("estimator_counters.rejected_outliers")) for r in rows if ok(r))
    upd = sum(_num(r.get("estimator_counters.updates")) for r in rows if ok(r))
    return rej / (rej + upd) if rej + upd > 0 else math.nan


def nees_band(n_runs: int, dof: int) -> tuple[float, float]:
    """95 % band of the mean of ``n_runs`` chi-square(``dof``) NEES values."""
    k = n_runs * dof
    return float(chi2.ppf(0.025, k) / n_runs), float(chi2.ppf(0.975, k) / n_runs)


def per_seed(rows: dict[int, Row], seeds: Sequence[int], metric) -> np.ndarray:
    return np.array([metric(rows[s]) if ok(rows.get(s)) else math.nan for s in seeds], float)


def _interval(stats: np.ndarray) -> list[float]:
    finite = stats[np.isfinite(stats)]
    if finite.size < 0.5 * stats.size:
        return [math.nan, math.nan]
    tail = 100 * (1 - CONFIDENCE) / 2
    lo, hi = np.percentile(finite, [tail, 100 - tail])
    return [float(lo), float(hi)]


def _nanmean_rows(v: np.ndarray) -> np.ndarray:
    finite = np.isfinite(v)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(finite.any(axis=1), np.where(finite, v, 0).sum(1) / finite.sum(1), np.nan)


def _median_rows(v: np.ndarray) -> np.ndarray:
    """Median of each row, NaN entries dropped, inf kept (a run that never got there)."""
    out = np.full(v.shape[0], np.nan)
    for i, row in enumerate(v):
        kept = row[~np.isnan(row)]
        if kept.size:
            out[i] = np.median(kept)
    return out


def statistic(kind: str):
    return _median_rows if kind == "median" else _nanmean_rows


def summarise(
    values: np.ndarray, reference: np.ndarray | None, kind: str = "mean", seed: int = 0
) -> dict[str, Any]:
    """Value, interval and (with a reference on the same seeds) % change and its interval."""
    stat = statistic(kind)
    rng = np.random.default_rng(seed)
    n = values.size
    draws = rng.integers(0, n, (RESAMPLES, n))
    value = float(stat(values[None, :])[0])
    out: dict[str, Any] = {"value": value, "ci95": _interval(stat(values[draws]))}
    if reference is not None:
        base = float(stat(reference[None, :])[0])
        with np.errstate(divide="ignore", invalid="ignore"):
            b = stat(reference[draws])
            changes = np.where(b != 0, 100.0 * (stat(values[draws]) - b) / b, np.nan)
        out["reference"] = base
        out["change_pct"] = (
            100.0 * (value - base) / base if base and math.isfinite(base) else math.nan
        )
        out["change_ci95"] = _interval(changes)
    return out


def fmt_change(entry: dict[str, Any]) -> str:
    """``-44 % [-52, -35]`` (NaN: ``-``)."""
    c = entry.get("change_pct", math.nan)
    if c is None or not math.isfinite(c):
        return "-"
    lo, hi = entry["change_ci95"]
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return f"{c:+.0f} %"
    return f"{c:+.0f} % [{lo:+.0f}, {hi:+.0f}]"


def fmt_value(entry: dict[str, Any], digits: int = 3) -> str:
    v = entry.get("value", math.nan)
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if math.isinf(v):
        return "never"
    return f"{v:.{digits}g}"
