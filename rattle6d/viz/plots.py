"""Figures of a run: parameter estimates, top view of the trajectory (plus ISS time panels).

Figures follow the paper's conventions: information-aware runs in red, plain
(gamma = 0) runs in blue, ground truth in black (Fig. "params"); global plan
in green, obstacles in red, start as a yellow dot (Figs. "rattle demo",
"excite"). The format follows the file's extension (``.pdf``, ``.svg``: vector;
``.png`` at ``PNG_DPI``; see :mod:`rattle6d.viz.figure_file`). Layouts are
constrained and legends sit outside the axes, so nothing is clipped and no
legend covers data. The comparison figure is :mod:`rattle6d.viz.comparison`.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from rattle6d.viz._atomic import VizError
from rattle6d.viz.comparison import comparison_figure, plot_comparison
from rattle6d.viz.figure_file import (
    FIGURE_FORMATS,
    PNG_DPI,
    figure_format,
    save_figure,
    write_figure,
)
from rattle6d.viz.run_log import RunLog
from rattle6d.viz.style import (
    INFO_COLOR,
    NOMINAL_COLOR,
    TRUTH_COLOR,
    parameter_label,
    parameter_unit,
)
from rattle6d.viz.time_panels import draw_altitude, draw_attitude
from rattle6d.viz.top_view import draw_top_view

#: Kept for callers of the PNG-only version.
DPI = PNG_DPI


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


def estimates_figure(log: RunLog, title: str | None = None) -> Figure:
    """Paper Fig. "params": one panel per parameter, estimate with 1-sigma band, truth.

    The legend sits below the panels (it never covers an estimate).

    Args:
        log: The run.
        title: Figure title (default: scenario, mode and planner kind).

    Returns:
        The open figure (write it with :func:`save_figure`).
    """
    p = len(log.param_names)
    if p == 0:
        raise VizError("plot_estimates needs at least one estimated parameter, got none")
    ncols = min(p, 2 if p <= 4 else 4)
    nrows = math.ceil(p / ncols)
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(4.0 * ncols, 2.5 * nrows + 0.7),
        squeeze=False,
        sharex=True,
        layout="constrained",
    )
    color = INFO_COLOR if log.info_aware else NOMINAL_COLOR
    kind = "information-aware" if log.info_aware else "nominal (gamma = 0)"
    swaps = _truth_changes(log.t_s, log.theta_true)
    t = log.t_s
    for i, name in enumerate(log.param_names):
        ax = axes[i // ncols][i % ncols]
        est, std, truth = log.theta_est[:, i], log.theta_std[:, i], log.theta_true[:, i]
        ax.fill_between(
            t,
            est - std,
            est + std,
            color=color,
            alpha=0.22,
            linewidth=0,
            label="estimate $\\pm$ 1 sigma",
        )
        ax.plot(t, est, color=color, lw=1.4, label="estimate")
        ax.step(t, truth, where="post", color=TRUTH_COLOR, lw=1.1, ls="--", label="truth")
        for j, ts in enumerate(swaps):
            ax.axvline(ts, color="0.4", lw=0.8, ls=":", label="payload change" if j == 0 else None)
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
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(
        handles, labels, loc="outside lower center", ncols=len(labels), fontsize=8, frameon=False
    )
    fig.suptitle(title or f"{log.scenario_name} ({log.mode}): parameter estimates, {kind}")
    return fig


def plot_estimates(log: RunLog, path: Path | str, title: str | None = None) -> Path:
    """Write :func:`estimates_figure` to ``path`` (``.pdf``, ``.svg`` or ``.png``).

    Args:
        log: The run.
        path: File to write; its extension picks the format.
        title: Figure title (default: scenario, mode and planner kind).

    Returns:
        The path.

    Raises:
        VizError: Unsupported extension (nothing is written), or no parameters.
    """
    return write_figure(lambda: estimates_figure(log, title), path)


def trajectory_figure(log: RunLog, scenario, robot, title: str | None = None) -> Figure:
    """Paper Fig. "rattle demo": top view of world, plans, executed path and robot footprint.

    A 6-DOF (ISS) run also gets the height z(t) and the attitude (roll, pitch,
    yaw)(t) beside the top view, which projects onto x-y.

    Args:
        log: The run (positions in the world frame).
        scenario: The :class:`~rattle6d.scenario.scenario.Scenario` run (world, start, goal).
        robot: The :class:`~rattle6d.model.robot.Robot` (collision parts for footprints).
        title: Figure title (default: scenario name and planner kind).

    Returns:
        The open figure (write it with :func:`save_figure`).
    """
    kind = "information-aware" if log.info_aware else "nominal (gamma = 0)"
    if log.spec.planar:
        fig, ax = plt.subplots(figsize=(7.5, 6.0), layout="constrained")
        draw_top_view(ax, log, scenario, robot)
        ax.set_title("top view (table frame)", fontsize=10)
    else:
        fig = plt.figure(figsize=(12.5, 6.5), layout="constrained")
        grid = fig.add_gridspec(2, 2, width_ratios=(1.0, 1.0))
        ax = fig.add_subplot(grid[:, 0])
        draw_top_view(ax, log, scenario, robot)
        ax.set_title("top view (ISS frame, x-y)", fontsize=10)
        ax_z = fig.add_subplot(grid[0, 1])
        draw_altitude(ax_z, log, scenario)
        ax_z.set_title("height of CM0", fontsize=10)
        ax_att = fig.add_subplot(grid[1, 1], sharex=ax_z)
        draw_attitude(ax_att, log, scenario)
        ax_att.set_title("attitude of the body frame", fontsize=10)
        ax_z.tick_params(labelbottom=False)
    fig.suptitle(title or f"{log.scenario_name}: {kind}")
    return fig


def plot_trajectory(
    log: RunLog, scenario, robot, path: Path | str, title: str | None = None
) -> Path:
    """Write :func:`trajectory_figure` to ``path`` (``.pdf``, ``.svg`` or ``.png``).

    Args:
        log: The run.
        scenario: The scenario run.
        robot: The robot run.
        path: File to write; its extension picks the format.
        title: Figure title.

    Returns:
        The path.

    Raises:
        VizError: Unsupported extension (nothing is written).
    """
    return write_figure(lambda: trajectory_figure(log, scenario, robot, title), path)


__all__ = [
    "DPI",
    "FIGURE_FORMATS",
    "INFO_COLOR",
    "NOMINAL_COLOR",
    "PNG_DPI",
    "TRUTH_COLOR",
    "comparison_figure",
    "estimates_figure",
    "figure_format",
    "parameter_label",
    "parameter_unit",
    "plot_comparison",
    "plot_estimates",
    "plot_trajectory",
    "save_figure",
    "trajectory_figure",
    "write_figure",
]
