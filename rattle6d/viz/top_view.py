"""Top (x-y) view of a run on a Matplotlib axis: world, plans, executed path, robot footprints."""

from __future__ import annotations

import numpy as np
from matplotlib.patches import Circle, Polygon, Rectangle

from rattle6d.viz.footprint import (
    body_poses,
    obstacle_footprint_xy,
    payload_part_names,
    robot_footprints_xy,
)
from rattle6d.viz.run_log import RunLog
from rattle6d.world.geometry import BoxObstacle, EllipsoidObstacle, SphereObstacle

GLOBAL_COLOR = "tab:green"
OBSTACLE_COLOR = "tab:red"
LOCAL_COLOR = "tab:red"
PATH_COLOR = "tab:blue"
ROBOT_COLOR = "0.35"
PAYLOAD_COLOR = "tab:orange"
START_COLOR = "gold"

#: Margin around the plans and path when the keep-in is much larger than them [m].
VIEW_MARGIN_M = 0.5


def _view_box(log: RunLog, scenario, robot_radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """x-y window: the moving area plus a margin, clipped to the keep-in bounds."""
    pts = [
        log.positions_true_m[:, :2],
        np.atleast_2d(scenario.start.position_m)[:, :2],
        np.atleast_2d(scenario.goal.position_m)[:, :2],
    ]
    for arr in (log.global_plan_positions, log.global_waypoints, log.local_plans.reshape(-1, 3)):
        if arr.size:
            pts.append(arr[:, :2])
    allp = np.vstack(pts)
    allp = allp[np.all(np.isfinite(allp), axis=1)]
    lo = allp.min(axis=0) - robot_radius_m - VIEW_MARGIN_M
    hi = allp.max(axis=0) + robot_radius_m + VIEW_MARGIN_M
    bounds = scenario.world.keep_in_bounds()
    pad = 0.05
    lo = np.maximum(lo, np.asarray(bounds.min_m[:2]) - pad)
    hi = np.minimum(hi, np.asarray(bounds.max_m[:2]) + pad)
    return lo, hi


def _in_view(poly: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    return bool(np.all(poly.max(axis=0) >= lo) and np.all(poly.min(axis=0) <= hi))


def _z_overlaps(z_lo: float, z_hi: float, band: tuple[float, float] | None) -> bool:
    return band is None or (z_hi >= band[0] and z_lo <= band[1])


def _obstacle_z_range(obs) -> tuple[float, float]:
    if isinstance(obs, SphereObstacle):
        r = obs.radius_m
        return obs.center_m[2] - r, obs.center_m[2] + r
    if isinstance(obs, EllipsoidObstacle):
        sigma = obs.rotation @ np.diag(np.asarray(obs.radii_m) ** 2) @ obs.rotation.T
        r = float(np.sqrt(sigma[2, 2]))
        return obs.center_m[2] - r, obs.center_m[2] + r
    r = (
        float(np.linalg.norm(np.asarray(getattr(obs, "size_m", (0, 0, 0))) / 2))
        if isinstance(obs, BoxObstacle)
        else float(np.hypot(obs.radius_m, obs.length_m / 2))
    )
    return obs.center_m[2] - r, obs.center_m[2] + r


def draw_world(
    ax, scenario, lo: np.ndarray, hi: np.ndarray, z_band_m: tuple[float, float] | None = None
) -> None:
    """Keep-in boxes as outlines, keep-out boxes and obstacles filled (x-y footprints).

    Args:
        ax: Matplotlib axis.
        scenario: Scenario (its world).
        lo: Lower x-y corner of the view [m] (shapes outside are skipped).
        hi: Upper x-y corner of the view [m].
        z_band_m: Only shapes reaching into this height band are drawn (ISS: the
            heights the robot visits); ``None`` draws all.
    """
    world = scenario.world
    keep_in = [b for b in world.keep_in if _z_overlaps(b.min_m[2], b.max_m[2], z_band_m)]
    keep_out = [b for b in world.keep_out if _z_overlaps(b.min_m[2], b.max_m[2], z_band_m)]
    for i, box in enumerate(keep_in):
        (x0, y0), (x1, y1) = box.min_m[:2], box.max_m[:2]
        ax.add_patch(
            Rectangle(
                (x0, y0),
                x1 - x0,
                y1 - y0,
                fill=False,
                ec="0.25",
                lw=1.2,
                label="keep-in" if i == 0 else None,
                zorder=1,
            )
        )
    for i, box in enumerate(keep_out):
        (x0, y0), (x1, y1) = box.min_m[:2], box.max_m[:2]
        ax.add_patch(
            Rectangle(
                (x0, y0),
                x1 - x0,
                y1 - y0,
                fc="0.55",
                ec="0.3",
                alpha=0.6,
                hatch="//",
                label="keep-out" if i == 0 else None,
                zorder=2,
            )
        )
    labelled = False
    for obs in world.obstacles:
        poly = obstacle_footprint_xy(obs)
        if not _in_view(poly, lo, hi) or not _z_overlaps(*_obstacle_z_range(obs), z_band_m):
            continue
        ax.add_patch(
            Polygon(
                poly,
                closed=True,
                fc=OBSTACLE_COLOR,
                ec="darkred",
                alpha=0.55,
                lw=0.8,
                label=None if labelled else "obstacle",
                zorder=2,
            )
        )
        labelled = True


def draw_robot(ax, robot, pose: np.ndarray, label: str | None, alpha: float) -> None:
    """Footprint of every collision part (payload parts in orange)."""
    payload = payload_part_names(robot)
    first_robot = first_payload = True
    for name, poly in robot_footprints_xy(robot, pose):
        is_payload = name in payload
        color = PAYLOAD_COLOR if is_payload else ROBOT_COLOR
        lab = None
        if label is not None and is_payload and first_payload:
            lab, first_payload = f"payload ({label})", False
        elif label is not None and not is_payload and first_robot:
            lab, first_robot = f"robot ({label})", False
        ax.add_patch(
            Polygon(poly, closed=True, fc=color, ec="k", lw=0.6, alpha=alpha, label=lab, zorder=2.5)
        )
    heading = pose[:2, 0] * 0.15
    ax.arrow(
        pose[0, 3],
        pose[1, 3],
        heading[0],
        heading[1],
        width=0.006,
        color="k",
        zorder=2.6,
        length_includes_head=True,
    )


def draw_top_view(ax, log: RunLog, scenario, robot) -> None:
    """Draw the whole top view of a run on ``ax`` (see :func:`rattle6d.viz.plots.plot_trajectory`).

    Args:
        ax: Matplotlib axis.
        log: The run.
        scenario: Scenario run (world, start, goal).
        robot: Robot (collision parts).
    """
    radius = robot.bounding_radius_m
    lo, hi = _view_box(log, scenario, radius)
    z = log.positions_true_m[:, 2]
    band = None if log.spec.planar else (float(z.min()) - radius, float(z.max()) + radius)
    draw_world(ax, scenario, lo, hi, band)
    for i, plan in enumerate(log.local_plans):
        ax.plot(
            plan[:, 0],
            plan[:, 1],
            color=LOCAL_COLOR,
            lw=0.7,
            alpha=0.55,
            label="local plans" if i == 0 else None,
            zorder=3,
        )
    gp = log.global_plan_positions
    if len(gp):
        ax.plot(gp[:, 0], gp[:, 1], color=GLOBAL_COLOR, lw=2.0, label="global plan", zorder=3)
    wp = log.global_waypoints
    if len(wp):
        ax.plot(
            wp[:, 0],
            wp[:, 1],
            "o",
            color=GLOBAL_COLOR,
            mec="k",
            ms=4.5,
            mew=0.5,
            label="waypoints",
            zorder=4,
        )
    pos = log.positions_true_m
    ax.plot(pos[:, 0], pos[:, 1], color=PATH_COLOR, lw=1.6, label="executed", zorder=4)
    valid = np.flatnonzero(log.valid_rows)
    if len(valid):  # footprints at the first and last finite truth states
        poses = body_poses(log.mode, log.x_true[[valid[0], valid[-1]]])
        draw_robot(ax, robot, poses[0], "start", 0.35)
        draw_robot(ax, robot, poses[1], "end", 0.7)
    goal = scenario.goal
    ax.add_patch(
        Circle(
            goal.position_m[:2],
            goal.tolerance_m,
            fill=False,
            ec="k",
            ls="--",
            lw=1.2,
            zorder=6,
            label="goal region",
        )
    )
    ax.plot(*goal.position_m[:2], "*", color="k", ms=10, zorder=7)
    ax.plot(
        *scenario.start.position_m[:2],
        "o",
        color=START_COLOR,
        mec="k",
        ms=9,
        zorder=7,
        label="start",
    )
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.25)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0.0)
