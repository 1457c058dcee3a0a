"""The campaign's figure: per cell, the % change of each metric with its 95 % interval.

One panel per metric (final variance and absolute error of each parameter, time
to goal, fuel), one line per compared group: the change of the mean against the
group's reference as a dot, the paired bootstrap interval as a bar, zero marked.
A campaign without comparisons shows the groups' means with their intervals
instead. The format follows the file's extension
(:func:`rattle6d.viz.figure_file.write_figure`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
from matplotlib.figure import Figure

from rattle6d.viz.figure_file import write_figure
from rattle6d.viz.style import INFO_COLOR, NOMINAL_COLOR, parameter_label, variance_label


def group_labels(groups: list[dict[str, Any]]) -> list[str]:
    """Short labels: the last part of each key unless two keys share it; scenario, mode if mixed."""
    keys = list(dict.fromkeys(k for g in groups for k in g["settings"]))
    tails = [k.rsplit(".", 1)[-1] for k in keys]
    short = {k: (t if tails.count(t) == 1 else k) for k, t in zip(keys, tails, strict=True)}
    scenarios = {g["scenario"] for g in groups}
    modes = {g["mode"] for g in groups}
    labels = []
    for g in groups:
        parts = [f"{short[k]}={_fmt(v)}" for k, v in g["settings"].items()]
        if len(scenarios) > 1:
            parts.insert(0, g["scenario"])
        if len(modes) > 1 or not parts:
            parts.append(g["mode"])
        labels.append(", ".join(parts))
    return labels


def _fmt(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _axis_label(metric: str, change: bool) -> str:
    kind, _, param = metric.partition("/")
    if change:
        names = {"time_to_goal_s": "time to goal", "fuel_Ns": "fuel"}
        name = {"variance": f"var {param}", "error": f"|error| {param}"}.get(kind)
        return f"{name or names[metric]}: change [%]"
    if kind == "variance":
        return variance_label(param, "final ")
    if kind == "error":
        return parameter_label(param, "final |error| ")
    return {"time_to_goal_s": "time to goal [s]", "fuel_Ns": "fuel (impulse) [N s]"}[metric]


def campaign_figure(summary: dict[str, Any]) -> Figure:
    """Changes vs the references with intervals (or means, without comparisons), per metric."""
    compared = [g for g in summary["groups"] if g["change_pct"]]
    groups = compared or summary["groups"]
    change = bool(compared)
    metrics = list(groups[0]["change_pct" if change else "metrics"]) if groups else []
    ncols = min(4, max(len(metrics), 1))
    nrows = max(1, math.ceil(len(metrics) / ncols))
    height = 0.9 + 0.28 * max(len(groups), 2)
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(3.1 * ncols + 1.6, height * nrows + 0.6),
        squeeze=False,
        sharey=True,
        layout="constrained",
    )
    labels = group_labels(groups)
    y = list(range(len(groups)))
    for i, metric in enumerate(metrics):
        ax = axes[i // ncols][i % ncols]
        for j, g in enumerate(groups):
            entry = g["change_pct" if change else "metrics"][metric]
            value = entry["value" if change else "mean"]
            lo, hi = entry["ci95"]
            color = INFO_COLOR if g["mode"] == "info" else NOMINAL_COLOR
            if value is None or not math.isfinite(value):
                ax.text(0.02, j, "n/a", va="center", fontsize=7, transform=ax.get_yaxis_transform())
                continue
            if lo is not None and hi is not None and math.isfinite(lo) and math.isfinite(hi):
                ax.plot([lo, hi], [j, j], color=color, lw=2.0, alpha=0.5, solid_capstyle="butt")
            ax.plot([value], [j], "o", color=color, ms=4)
        if change:
            ax.axvline(0.0, color="0.3", lw=0.8)
        ax.set_xlabel(_axis_label(metric, change), fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, axis="x", alpha=0.3)
        ax.set_yticks(y, labels, fontsize=7)
        ax.set_ylim(len(groups) - 0.5, -0.5)
    for k in range(len(metrics), nrows * ncols):
        axes[k // ncols][k % ncols].set_visible(False)
    what = "change vs reference, 95 % bootstrap interval" if change else "mean, 95 % interval"
    fig.suptitle(f"{summary['campaign']}: {what} ({summary['recorded']} runs)", fontsize=10)
    return fig


def plot_campaign(summary: dict[str, Any], path: Path | str) -> Path:
    """Write :func:`campaign_figure` to ``path`` (``.pdf``, ``.svg`` or ``.png``)."""
    return write_figure(lambda: campaign_figure(summary), path)
