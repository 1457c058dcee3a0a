"""Information-aware vs nominal runs in one figure, with the comparison table's own numbers.

Row 1 holds the final *variance* per parameter (the paper's Table "hardware"
reports the % change of the final variance), row 2 the final absolute error
``|theta_est - theta_true|``, row 3 the time to goal and the fuel. Each panel
shows the mean over the runs as a bar and every run as a dot; its title is the
% change of the mean relative to the nominal runs, computed exactly as the
table of ``rattle6d compare`` (mean over the runs that have a value, then
``100 (info - nominal) / nominal``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from rattle6d.viz._atomic import VizError
from rattle6d.viz.figure_file import write_figure
from rattle6d.viz.style import INFO_COLOR, NOMINAL_COLOR, parameter_label, variance_label


def _values(results: Sequence[dict[str, Any]], key: str, sub: str | None = None) -> np.ndarray:
    out = []
    for r in results:
        v = r.get(key)
        if sub is not None:
            v = v.get(sub) if isinstance(v, dict) else None
        out.append(float(v) if isinstance(v, int | float) and not isinstance(v, bool) else math.nan)
    return np.array(out, dtype=float)


def mean_of_finite(values: np.ndarray) -> float:
    """Mean over the finite entries (NaN when there are none)."""
    finite = values[np.isfinite(values)]
    return float(finite.mean()) if finite.size else math.nan


def percent_change(info: float, nominal: float) -> float:
    """``100 (info - nominal) / nominal`` (NaN when either is missing or nominal is 0)."""
    if not (math.isfinite(info) and math.isfinite(nominal)) or nominal == 0.0:
        return math.nan
    return 100.0 * (info - nominal) / nominal


def comparison_panels(
    results_info: Sequence[dict[str, Any]], results_nominal: Sequence[dict[str, Any]]
) -> dict[str, dict]:
    """Per-run values and the change of the means shown in each panel.

    Args:
        results_info: ``summary.json``-like dicts of the information-aware runs.
        results_nominal: The same for the gamma = 0 runs.

    Returns:
        ``{panel key: {"info": values, "nominal": values, "change_pct": float}}`` with
        keys ``variance/<name>``, ``error/<name>``, ``time_to_goal_s``, ``fuel_Ns``.
    """
    names: list[str] = []
    for r in (*results_info, *results_nominal):
        std = r.get("theta_std") if isinstance(r, dict) else None
        if not isinstance(std, dict):
            raise VizError(
                f"each result must be a dict holding a dict 'theta_std', got {type(std).__name__}"
            )
        names += [n for n in std if n not in names]
    sets = {"info": results_info, "nominal": results_nominal}
    raw: dict[str, dict[str, np.ndarray]] = {}
    for n in names:
        raw[f"variance/{n}"] = {k: _values(rs, "theta_std", n) ** 2 for k, rs in sets.items()}
        raw[f"error/{n}"] = {
            k: np.abs(_values(rs, "theta_est", n) - _values(rs, "theta_true", n))
            for k, rs in sets.items()
        }
    for key in ("time_to_goal_s", "fuel_Ns"):
        raw[key] = {k: _values(rs, key) for k, rs in sets.items()}
    return {
        key: {
            **v,
            "change_pct": percent_change(mean_of_finite(v["info"]), mean_of_finite(v["nominal"])),
        }
        for key, v in raw.items()
    }


def _group_panel(ax, panel: dict, ylabel: str) -> None:
    """Bars of the mean of each group with the individual runs as dots; change as title."""
    labels = []
    groups = (
        ("info-aware", panel["info"], INFO_COLOR),
        ("nominal", panel["nominal"], NOMINAL_COLOR),
    )
    for j, (label, vals, color) in enumerate(groups):
        finite = vals[np.isfinite(vals)]
        labels.append(label if finite.size == vals.size else f"{label}\n{finite.size}/{vals.size}")
        if finite.size:
            ax.bar(j, finite.mean(), width=0.6, color=color, alpha=0.35, edgecolor=color)
            jitter = np.linspace(-0.12, 0.12, finite.size) if finite.size > 1 else [0.0]
            ax.scatter(j + np.asarray(jitter), finite, color=color, s=18, zorder=3)
        else:
            ax.text(j, 0.0, "n/a", ha="center", va="bottom", fontsize=8)
    ax.set_xticks(range(len(groups)), labels, fontsize=8)
    ax.set_xlim(-0.6, len(groups) - 0.4)
    ax.set_ylabel(ylabel, fontsize=9)
    ax.set_ylim(bottom=0.0)
    ax.grid(True, axis="y", alpha=0.3)
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useOffset=False)
    if math.isfinite(panel["change_pct"]):
        # pad: above the axis' offset text (e.g. "1e-5") drawn at its top left corner
        ax.set_title(f"{panel['change_pct']:+.1f} % vs nominal", fontsize=9, pad=14)


def comparison_figure(
    results_info: Sequence[dict[str, Any]],
    results_nominal: Sequence[dict[str, Any]],
    title: str | None = None,
) -> Figure:
    """Information-aware vs nominal: final variance and error per parameter, time, fuel.

    A group label ``k/n`` says only k of n runs had a value (e.g. goal not reached).

    Args:
        results_info: ``summary.json``-like dicts of the information-aware runs, keys
            ``theta_std``, ``theta_est``, ``theta_true`` (dicts by parameter name),
            ``time_to_goal_s`` (``None`` if not reached), ``fuel_Ns``.
        results_nominal: The same for the gamma = 0 runs.
        title: Figure title.

    Returns:
        The open figure.
    """
    if not results_info and not results_nominal:
        raise VizError("plot_comparison needs at least one result, got two empty lists")
    panels = comparison_panels(results_info, results_nominal)
    names = [k.removeprefix("variance/") for k in panels if k.startswith("variance/")]
    ncols = max(len(names), 2)
    fig, axes = plt.subplots(
        3, ncols, figsize=(2.6 * ncols + 0.4, 7.8), squeeze=False, layout="constrained"
    )
    for i, name in enumerate(names):
        _group_panel(axes[0][i], panels[f"variance/{name}"], variance_label(name, "final "))
        _group_panel(axes[1][i], panels[f"error/{name}"], parameter_label(name, "final |error| "))
    for j in range(len(names), ncols):
        axes[0][j].set_visible(False)
        axes[1][j].set_visible(False)
    _group_panel(axes[2][0], panels["time_to_goal_s"], "time to goal [s]")
    _group_panel(axes[2][1], panels["fuel_Ns"], "fuel (impulse) [N s]")
    for j in range(2, ncols):
        axes[2][j].set_visible(False)
    n_i, n_n = len(results_info), len(results_nominal)
    fig.suptitle(
        title or f"information-aware ({n_i} runs) vs nominal ({n_n} runs): % change of the mean"
    )
    return fig


def plot_comparison(
    results_info: Sequence[dict[str, Any]],
    results_nominal: Sequence[dict[str, Any]],
    path: Path | str,
    title: str | None = None,
) -> Path:
    """Write :func:`comparison_figure` to ``path`` (``.pdf``, ``.svg`` or ``.png``).

    Args:
        results_info: Information-aware runs (see :func:`comparison_figure`).
        results_nominal: Nominal runs.
        path: File to write; its extension picks the format.
        title: Figure title.

    Returns:
        The path.

    Raises:
        VizError: Unsupported extension or malformed results (nothing is written).
    """
    return write_figure(lambda: comparison_figure(results_info, results_nominal, title), path)
