"""Visualisation layer: run log (NPZ contract with the loop), figures, meshcat replay.

Figures are written as PDF, SVG or PNG, by the file's extension.

Importing the package selects Matplotlib's Agg backend (no display needed).
"""

from rattle6d.viz._atomic import VizError, write_atomic, write_text_atomic
from rattle6d.viz.comparison import comparison_figure
from rattle6d.viz.figure_file import FIGURE_FORMATS, save_figure
from rattle6d.viz.plots import (
    estimates_figure,
    plot_comparison,
    plot_estimates,
    plot_trajectory,
    trajectory_figure,
)
from rattle6d.viz.run_log import RunLog
from rattle6d.viz.scene import SceneSummary, build_scene, build_scene_html
from rattle6d.viz.viewer import ReplayServer, serve_forever, serve_replay

__all__ = [
    "FIGURE_FORMATS",
    "ReplayServer",
    "RunLog",
    "SceneSummary",
    "VizError",
    "build_scene",
    "build_scene_html",
    "comparison_figure",
    "estimates_figure",
    "plot_comparison",
    "plot_estimates",
    "plot_trajectory",
    "save_figure",
    "serve_forever",
    "serve_replay",
    "trajectory_figure",
    "write_atomic",
    "write_text_atomic",
]
