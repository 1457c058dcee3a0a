"""Visualisation layer: run log (NPZ contract with the loop), PNG figures, meshcat replay.

Importing the package selects Matplotlib's Agg backend (no display needed).
"""

from rattle6d.viz._atomic import VizError, write_atomic, write_text_atomic
from rattle6d.viz.plots import plot_comparison, plot_estimates, plot_trajectory
from rattle6d.viz.run_log import RunLog
from rattle6d.viz.scene import SceneSummary, build_scene, build_scene_html
from rattle6d.viz.viewer import ReplayServer, serve_forever, serve_replay

__all__ = [
    "ReplayServer",
    "RunLog",
    "SceneSummary",
    "VizError",
    "build_scene",
    "build_scene_html",
    "plot_comparison",
    "plot_estimates",
    "plot_trajectory",
    "serve_forever",
    "serve_replay",
    "write_atomic",
    "write_text_atomic",
]
