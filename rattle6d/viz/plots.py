"""PNG figures of a run: parameter estimates, top view of the trajectory, run comparison.

Figures follow the paper's conventions: information-aware runs in red, plain
(gamma = 0) runs in blue, ground truth in black (Fig. "params"); global plan
in green, obstacles in red, start as a yellow dot (Figs. "rattle demo",
"excite"). Matplotlib runs on the Agg backend (no display) and every PNG is
written atomically (temporary file + ``os.replace``).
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

from rattle6d.viz._atomic import VizError, write_atomic
from rattle6d.viz.run_log import RunLog
from rattle6d.viz.top_view import draw_top_view

INFO_COLOR = "tab:red"
NOMINAL_COLOR = "tab:blue"
TRUTH_COLOR = "black"
DPI = 110

_UNITS = {"m": "kg", "alpha": "-"}
for _n in ("cx", "cy", "cz"):
    _UNITS[_n] = "m"
for _n in ("mcx", "mcy", "mcz"):
    _UNITS[_n] = "kg m"
for _n in ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"):
    _UNITS[_n] = _UNITS[_n + "_O"] = "kg m$^2$"


def parameter_unit(name: str) -> str:
    """SI unit of a parameter name (``m`` kg, ``cx`` m, ``Izz`` kg m^2, ``mcx`` kg m)."""
    return _UNITS.get(name, "-")


def parameter_label(name: str, prefix: str = "") -> str:
    """Axis label ``"<prefix>name [unit]"``."""
    return f"{prefix}{name} [{parameter_unit(name)}]"


def save_figure(fig: Figure, path: Path | str) -> Path:
    """Write a figure as PNG atomically and close it."""
    try:
        return write_atomic(path, lambda f: fig.savefig(f, format="png", dpi=DPI))
    finally:
        plt.close(fig)


def _truth_changes(t_s: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Times where any truth parameter changes (payload swaps)."""
    if len(t_s) < 2:
        return np.zeros(0)
    jumps = np.any(np.abs(np.diff(truth, axis=0)) > 1e-12 * (1 + np.abs(truth[1:])), axis=1)
    return t_s[1:][jumps]


def _ylim(est: np.ndarray, std: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """Limits holding the estimate and the truth, plus a few final sigmas, not the prior band."""
    core = np.concatenate([est[np.isfinite(est)], truth[np.isfinite(truth)]])
    if core.size == 0:
        return -1.0, 1.0
    lo, hi = float(core.min()), float(core.max())
    finite_std = std[np.isfinite(std)]
    sig = float(np.median(finite_std)) if finite_std.size else 0.0
    pad = max(0.12 * (hi - lo), 2.0 * sig, 1e-3 * max(abs(lo), abs(hi)), 1e-9)
    return lo - pad, hi + pad


def plot_estimates(log: RunLog, path: Path | str, title: str | None = None) -> Path:
    """Paper Fig. "params": one panel per parameter, estimate with 1-sigma band, truth.

    Args:
        log: The run.
        path: PNG file to write.
        title: Figure title (default: scenario, mode and planner kind).

    Returns:
        The PNG path.
    """
    p = len(log.param_names)
    if p == 0:
        raise VizError("plot_estimates needs at least one estimated parameter, got none")
    ncols = min(p, 2 if p <= 4 else 4)
    nrows = math.ceil(p / ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(4.2 * ncols, 2.7 * nrows), squeeze=False, sharex=True
    )
    color = INFO_COLOR if log.info_aware else NOMINAL_COLOR
    kind = "information-aware" if log.info_aware else "nominal (gamma = 0)"
    swaps = _truth_changes(log.t_s, log.theta_true)
    t = log.t_s
    for i, name in enumerate(log.param_names):
        ax = axes[i // ncols][i % ncols]
        est, std, truth = log.theta_est[:, i], log.theta_std[:, i], log.theta_true[:, i]
        ax.fill_between(
            t, est - std, est + std, color=color, alpha=0.22, linewidth=0, label="1-sigma"
        )
        ax.plot(t, est, color=color, lw=1.4, label="estimate")
        ax.step(t, truth, where="post", color=TRUTH_COLOR, lw=1.1, ls="--", label="truth")
        for ts in swaps:
            ax.axvline(ts, color="0.4", lw=0.8, ls=":")
        ax.set_ylim(*_ylim(est, std, truth))
        if len(t) == 0:
            ax.text(0.5, 0.5, "no samples", transform=ax.transAxes, ha="center", va="center")
        ax.set_ylabel(parameter_label(name))
        ax.grid(True, alpha=0.3)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useOffset=False)
        if i // ncols == nrows - 1 or i + ncols >= p:
            ax.set_xlabel("t [s]")
            ax.xaxis.set_tick_params(labelbottom=True)
    for j in range(p, nrows * ncols):
        axes[j // ncols][j % ncols].set_visible(False)
    axes[0][0].legend(loc="best", fontsize=8)
    fig.suptitle(title or f"{log.scenario_name} ({log.mode}): parameter estimates, {kind}")
    fig.tight_layout()
    return save_figure(fig, path)


def plot_trajectory(
    log: RunLog, scenario, robot, path: Path | str, title: str | None = None
) -> Path:
    """Paper Fig. "rattle demo": top view of world, plans, executed path and robot footprint.

    Args:
        log: The run (positions in the world frame; ISS runs are projected onto x-y).
        scenario: The :class:`~rattle6d.scenario.scenario.Scenario` run (world, start, goal).
        robot: The :class:`~rattle6d.model.robot.Robot` (collision parts for footprints).
        path: PNG file to write.
        title: Figure title (default: scenario name and planner kind).

    Returns:
        The PNG path.
    """
    fig, ax = plt.subplots(figsize=(7.5, 6.5))
    draw_top_view(ax, log, scenario, robot)
    kind = "information-aware" if log.info_aware else "nominal (gamma = 0)"
    frame = "table frame" if log.mode == "granite" else "ISS frame, projected on x-y"
    ax.set_title(title or f"{log.scenario_name}: {kind} ({frame})")
    fig.tight_layout()
    return save_figure(fig, path)


# -- comparison ---------------------------------------------------------------------------


def _values(results: Sequence[dict[str, Any]], key: str, sub: str | None = None) -> np.ndarray:
    out = []
    for r in results:
        v = r.get(key)
        if sub is not None:
            v = v.get(sub) if isinstance(v, dict) else None
        out.append(float(v) if isinstance(v, (int, float)) and v is not None else math.nan)
    return np.array(out, dtype=float)


def _group_panel(ax, groups, ylabel: str, title_change: bool = True) -> None:
    """Bars of the mean of each group with the individual runs as dots."""
    labels = []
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
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-4, 5), useOffset=False)
    means = [np.nanmean(g[1]) if np.any(np.isfinite(g[1])) else math.nan for g in groups]
    if title_change and len(means) == 2 and all(np.isfinite(means)) and means[1] > 0:
        ax.set_title(f"{100.0 * (means[0] / means[1] - 1.0):+.0f} % vs nominal", fontsize=9)


def plot_comparison(
    results_info: Sequence[dict[str, Any]],
    results_nominal: Sequence[dict[str, Any]],
    path: Path | str,
    title: str | None = None,
) -> Path:
    """Information-aware vs nominal runs: final std and error per parameter, time, fuel.

    Row 1 holds the final 1-sigma per parameter (the paper's variance-reduction
    figure), row 2 the final absolute error ``|theta_est - theta_true|``, row 3
    the time to goal and the fuel. Each panel shows the mean over runs as a bar
    and every run as a dot; titles give the change of the mean relative to the
    nominal runs; a group label ``k/n`` says only k of n runs had a value (e.g.
    goal not reached).

    Args:
        results_info: ``summary.json``-like dicts of the information-aware runs, keys
            ``theta_std``, ``theta_est``, ``theta_true`` (dicts by parameter name),
            ``time_to_goal_s`` (``None`` if not reached), ``fuel_Ns``.
        results_nominal: The same for the gamma = 0 runs.
        path: PNG file to write.
        title: Figure title.

    Returns:
        The PNG path.
    """
    if not results_info and not results_nominal:
        raise VizError("plot_comparison needs at least one result, got two empty lists")
    names: list[str] = []
    for r in (*results_info, *results_nominal):
        std = r.get("theta_std") if isinstance(r, dict) else None
        if not isinstance(std, dict):
            raise VizError(
                f"each result must be a dict holding a dict 'theta_std', got {type(std).__name__}"
            )
        names += [n for n in std if n not in names]
    ncols = max(len(names), 2)
    fig, axes = plt.subplots(3, ncols, figsize=(2.5 * ncols + 0.6, 7.8), squeeze=False)
    sets = (("info-aware", results_info, INFO_COLOR), ("nominal", results_nominal, NOMINAL_COLOR))
    for i, name in enumerate(names):
        _group_panel(
            axes[0][i],
            [(lab, _values(rs, "theta_std", name), c) for lab, rs, c in sets],
            parameter_label(name, "final std "),
        )
        _group_panel(
            axes[1][i],
            [
                (lab, np.abs(_values(rs, "theta_est", name) - _values(rs, "theta_true", name)), c)
                for lab, rs, c in sets
            ],
            parameter_label(name, "final |error| "),
        )
    for j in range(len(names), ncols):
        axes[0][j].set_visible(False)
        axes[1][j].set_visible(False)
    _group_panel(
        axes[2][0],
        [(lab, _values(rs, "time_to_goal_s"), c) for lab, rs, c in sets],
        "time to goal [s]",
    )
    _group_panel(
        axes[2][1],
        [(lab, _values(rs, "fuel_Ns"), c) for lab, rs, c in sets],
        "fuel (impulse) [N s]",
    )
    for j in range(2, ncols):
        axes[2][j].set_visible(False)
    n_i, n_n = len(results_info), len(results_nominal)
    fig.suptitle(title or f"information-aware ({n_i} runs) vs nominal ({n_n} runs)")
    fig.tight_layout()
    return save_figure(fig, path)
