"""meshcat replay of a run: world, plans, robot primitives and the animated executed trajectory.

:func:`build_scene` fills any meshcat ``Visualizer`` (a live server in
:mod:`rattle6d.viz.viewer`, or the recording window behind
:func:`build_scene_html`, which needs no server, socket or network).

Scene tree (under meshcat's ``/meshcat`` root): ``world/keep_in/<i>``
(translucent box + edges), ``world/keep_out/<i>``, ``world/obstacles/<name>``
(solid), ``plans/global``, ``plans/waypoints``, ``plans/local/<i>``,
``trajectory/executed`` (a line through the truth positions) with
``trajectory/tube`` (the same path as a thin tube: WebGL lines are one pixel
wide), ``markers/start``, ``markers/goal`` and ``robot/<collision part>``; the
``robot`` group is animated along the truth state (granite: pose from
(x, y, yaw) at z = 0). The ``/meshcat`` root is shifted so that the view centre
sits at the origin the orbit camera looks at. The standalone page shows the
simulated time of the replay in its top left corner while it plays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import coal
import meshcat
import meshcat.geometry as mg
import numpy as np
from meshcat.animation import Animation

from rattle6d.viz._atomic import VizError, write_text_atomic
from rattle6d.viz._static_html import RecordingWindow
from rattle6d.viz.footprint import body_poses, payload_part_names, shape_points_local
from rattle6d.viz.run_log import RunLog
from rattle6d.viz.tube import tube_mesh
from rattle6d.world.geometry import (
    AlignedBox,
    BoxObstacle,
    CylinderObstacle,
    EllipsoidObstacle,
    SphereObstacle,
)

#: Largest number of animation frames (the trajectory is subsampled to this).
MAX_FRAMES = 400
#: Height of the granite obstacles drawn above the table (they are 2 m prisms) [m].
GRANITE_DISPLAY_HEIGHT_M = 0.5
#: Colour of the executed path (line and tube).
PATH_COLOR = 0x1F4FBF

_ROT_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])


@dataclass(frozen=True)
class SceneSummary:
    """What :func:`build_scene` put in the scene.

    Attributes:
        paths: meshcat paths of the objects set.
        n_frames: Animation frames (keyframes of the robot).
        duration_s: Animated run time [s].
        keyframe_clip_s: Time of each keyframe in the animation clip [s] (replay time).
        keyframe_sim_s: Simulated time of each keyframe [s].
    """

    paths: tuple[str, ...]
    n_frames: int
    duration_s: float
    keyframe_clip_s: tuple[float, ...] = ()
    keyframe_sim_s: tuple[float, ...] = ()


def _pose(rotation: np.ndarray, center) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = rotation, np.asarray(center, dtype=float)
    return t


def _line(points: np.ndarray, color: int) -> mg.Line:
    pts = np.ascontiguousarray(np.asarray(points, dtype=np.float32).T)
    return mg.Line(mg.PointsGeometry(pts), mg.LineBasicMaterial(color=color))


def _box_edges(size, color: int) -> mg.LineSegments:
    half = 0.5 * np.asarray(size, dtype=float)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
    pts = np.array([corners[i] for e in edges for i in e], dtype=np.float32).T
    return mg.LineSegments(
        mg.PointsGeometry(np.ascontiguousarray(pts)), mg.LineBasicMaterial(color=color)
    )


def _coal_geometry(geometry: coal.CollisionGeometry):
    """Meshcat geometry and intrinsic transform of a coal primitive (AABB box fallback)."""
    if isinstance(geometry, coal.Box):
        return mg.Box((2.0 * np.asarray(geometry.halfSide)).tolist()), np.eye(4)
    if isinstance(geometry, coal.Cylinder):
        return mg.Cylinder(2.0 * geometry.halfLength, geometry.radius), _ROT_Y_TO_Z
    if isinstance(geometry, coal.Sphere):
        return mg.Sphere(geometry.radius), np.eye(4)
    if isinstance(geometry, coal.Ellipsoid):
        return mg.Ellipsoid(np.asarray(geometry.radii, dtype=float)), np.eye(4)
    pts = shape_points_local(geometry)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return mg.Box((hi - lo).tolist()), _pose(np.eye(3), 0.5 * (lo + hi))


def _table_z_m(robot) -> float:
    """Lowest point of the robot at CM0 = origin: the granite table plane [m]."""
    return min(
        float(
            (
                (shape_points_local(p.geometry) @ p.placement_in_body[:3, :3].T)
                + p.placement_in_body[:3, 3]
            )[:, 2].min()
        )
        for p in robot.collision_parts
    )


def _draw_world(vis, scenario, z_table: float | None) -> None:
    world = scenario.world
    for i, box in enumerate(world.keep_in):
        lo, hi = np.asarray(box.min_m, dtype=float), np.asarray(box.max_m, dtype=float)
        if z_table is not None:
            lo[2], hi[2] = z_table - 0.03, z_table
        size, center = hi - lo, 0.5 * (lo + hi)
        node = vis[f"world/keep_in/{i}"]
        node["faces"].set_object(
            mg.Box(size.tolist()),
            mg.MeshLambertMaterial(color=0x9FB7D0, opacity=0.6 if z_table is not None else 0.08),
        )
        node["edges"].set_object(_box_edges(size, 0x355D8A))
        node.set_transform(_pose(np.eye(3), center))
    for i, box in enumerate(world.keep_out):
        b = _clip_granite(box, z_table, 0.05)
        vis[f"world/keep_out/{i}"].set_object(
            mg.Box(list(b.size_m)), mg.MeshLambertMaterial(color=0x777777, opacity=0.5)
        )
        vis[f"world/keep_out/{i}"].set_transform(_pose(np.eye(3), b.center_m))
    used: set[str] = set()
    for i, obs in enumerate(world.obstacles):
        name = obs.name or f"obstacle_{i}"
        name = name if name not in used else f"{name}_{i}"
        used.add(name)
        center = np.asarray(obs.center_m, dtype=float)
        pose = _pose(obs.rotation, center)
        h = GRANITE_DISPLAY_HEIGHT_M
        if isinstance(obs, BoxObstacle):
            size = list(obs.size_m)
            if z_table is not None:
                size[2], pose[2, 3] = h, z_table + 0.5 * h
            geom, intrinsic = mg.Box(size), np.eye(4)
        elif isinstance(obs, CylinderObstacle):
            length = obs.length_m
            if z_table is not None:
                length, pose[2, 3] = h, z_table + 0.5 * h
            geom, intrinsic = mg.Cylinder(length, obs.radius_m), _ROT_Y_TO_Z
        elif isinstance(obs, SphereObstacle):
            geom, intrinsic = mg.Sphere(obs.radius_m), np.eye(4)
        elif isinstance(obs, EllipsoidObstacle) and z_table is not None:
            # Granite ellipses are 2-D (z semi-axis 1 m): draw the elliptic prism.
            pose[2, 3] = z_table + 0.5 * h
            intrinsic = np.diag([obs.radii_m[0], obs.radii_m[1], 1.0, 1.0]) @ _ROT_Y_TO_Z
            geom = mg.Cylinder(h, 1.0)
        elif isinstance(obs, EllipsoidObstacle):
            geom, intrinsic = mg.Ellipsoid(np.asarray(obs.radii_m, dtype=float)), np.eye(4)
        else:  # pragma: no cover - World only holds the four types
            continue
        node = vis[f"world/obstacles/{name}"]
        node.set_object(geom, mg.MeshLambertMaterial(color=0xCC3333))
        node.set_transform(pose @ intrinsic)


def _clip_granite(box: AlignedBox, z_table: float | None, height_m: float) -> AlignedBox:
    if z_table is None:
        return box
    return AlignedBox(
        (box.min_m[0], box.min_m[1], z_table), (box.max_m[0], box.max_m[1], z_table + height_m)
    )


def _draw_plans(vis, log: RunLog, scenario) -> None:
    if len(log.global_plan_positions) >= 2:
        vis["plans/global"].set_object(_line(log.global_plan_positions, 0x22AA22))
    if len(log.global_waypoints):
        wp = np.ascontiguousarray(log.global_waypoints.T.astype(np.float32))
        colors = np.tile(np.array([[0.1], [0.6], [0.1]], dtype=np.float32), (1, wp.shape[1]))
        vis["plans/waypoints"].set_object(mg.PointCloud(wp, colors, size=0.04))
    for i, plan in enumerate(log.local_plans):
        ok = np.all(np.isfinite(plan), axis=1)
        if ok.sum() >= 2:
            vis[f"plans/local/{i:03d}"].set_object(_line(plan[ok], 0xDD4444))
    executed = log.positions_true_m[log.valid_rows]
    if len(executed) >= 2:
        vis["trajectory/executed"].set_object(_line(executed, PATH_COLOR))
        extent = float(np.max(np.ptp(executed, axis=0)))
        vertices, faces = tube_mesh(executed, float(np.clip(0.01 * extent, 0.008, 0.03)))
        if len(faces):
            vis["trajectory/tube"].set_object(
                mg.TriangularMeshGeometry(vertices, faces), mg.MeshLambertMaterial(color=PATH_COLOR)
            )
    vis["markers/start"].set_object(mg.Sphere(0.03), mg.MeshLambertMaterial(color=0xFFCC00))
    vis["markers/start"].set_transform(_pose(np.eye(3), scenario.start.position_m))
    vis["markers/goal"].set_object(
        mg.Sphere(scenario.goal.tolerance_m), mg.MeshLambertMaterial(color=0x22AA22, opacity=0.35)
    )
    vis["markers/goal"].set_transform(_pose(np.eye(3), scenario.goal.position_m))


def _draw_robot(vis, robot) -> None:
    payload = payload_part_names(robot)
    for part in robot.collision_parts:
        geom, intrinsic = _coal_geometry(part.geometry)
        color = 0xFF8C1A if part.name in payload else 0xB8BEC6
        node = vis[f"robot/{part.name}"]
        node.set_object(geom, mg.MeshLambertMaterial(color=color))
        node.set_transform(part.placement_in_body @ intrinsic)


def _set_view(vis, log: RunLog, scenario, robot, z_table: float | None) -> None:
    """Centre the scene on the moving area and aim the default camera at it from above-behind.

    meshcat's orbit camera always looks at the page's origin, so the whole ``/meshcat``
    tree is shifted by minus the view centre (object poses below it stay in the world
    frame); the default grid is hidden (the granite table is drawn instead).
    """
    vis["/Grid"].set_property("visible", False)
    if z_table is not None:
        b = scenario.world.keep_in_bounds()
        lo, hi = np.asarray(b.min_m[:2]), np.asarray(b.max_m[:2])
        center = np.array([*(0.5 * (lo + hi)), z_table])
        extent = float(np.max(hi - lo))
    else:
        vis["/Axes"].set_property("visible", False)
        pts = np.vstack(
            [
                log.positions_true_m,
                log.global_plan_positions.reshape(-1, 3),
                np.atleast_2d(scenario.start.position_m),
                np.atleast_2d(scenario.goal.position_m),
            ]
        )
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        center = 0.5 * (lo + hi)
        extent = float(np.max(hi - lo)) + 2.0 * robot.bounding_radius_m
    vis.set_transform(_pose(np.eye(3), -center))
    vis["/Axes"].set_transform(_pose(np.eye(3), -center))  # at the world origin
    offset = 1.3 * max(extent, 0.5) * np.array([-0.45, -0.8, 0.75])
    # The camera object lives in meshcat's y-up "rotated" frame: world (x, y, z) = (x, -z, y).
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [float(offset[0]), float(offset[2]), float(-offset[1])]
    )


def _frame_indices(t_s: np.ndarray, max_frames: int) -> np.ndarray:
    k = len(t_s)
    if k <= max_frames:
        return np.arange(k)
    return np.unique(np.linspace(0, k - 1, max_frames).round().astype(int))


def build_scene(
    vis: meshcat.Visualizer,
    log: RunLog,
    scenario,
    robot,
    *,
    max_frames: int = MAX_FRAMES,
    playback_speed: float = 1.0,
    fps: int = 30,
) -> SceneSummary:
    """Fill a meshcat visualizer with the replay of a run.

    Args:
        vis: Any meshcat visualizer (live server or :class:`RecordingWindow`).
        log: The run.
        scenario: The scenario run (world, start, goal).
        robot: The robot (collision parts, drawn as primitives; payload in orange).
        max_frames: Largest number of animation keyframes (the log is subsampled).
        playback_speed: Replay speed relative to the run's real time (> 0).
        fps: Animation frame rate.

    Returns:
        What was drawn.
    """
    if not playback_speed > 0 or max_frames < 2:
        raise VizError(
            f"playback_speed must be > 0 and max_frames >= 2, got {playback_speed}, {max_frames}"
        )
    z_table = _table_z_m(robot) if log.spec.planar else None
    window = vis.window
    before = set(window.paths) if isinstance(window, RecordingWindow) else set()
    _draw_world(vis, scenario, z_table)
    _draw_plans(vis, log, scenario)
    _draw_robot(vis, robot)
    _set_view(vis, log, scenario, robot, z_table)
    valid = np.flatnonzero(log.valid_rows)
    idx = valid[_frame_indices(log.t_s[valid], max_frames)]
    if len(idx):
        poses = body_poses(log.mode, log.x_true[idx])
        t_rel = log.t_s[idx] - log.t_s[idx[0]]
    else:  # nothing logged: show the robot at the scenario's start
        start = scenario.start
        poses = body_poses("iss", np.r_[start.position_m, start.attitude_quat_xyzw])
        t_rel = np.zeros(1)
    vis["robot"].set_transform(poses[0])
    frames: list[int] = []
    if len(idx) >= 2:
        anim = Animation(default_framerate=fps)
        for t, pose in zip(t_rel, poses, strict=True):
            frame = max(frames[-1] + 1 if frames else 0, math.floor(t * fps / playback_speed + 0.5))
            with anim.at_frame(vis, frame) as f:
                f["robot"].set_transform(pose)
            frames.append(frame)
        vis.set_animation(anim, play=True, repetitions=1)
    paths = (
        tuple(p for p in window.paths if p not in before)
        if isinstance(window, RecordingWindow)
        else ()
    )
    sim_s = log.t_s[idx] if len(idx) >= 2 else np.zeros(0)
    return SceneSummary(
        paths,
        len(idx),
        float(t_rel[-1]),
        tuple(f / fps for f in frames),
        tuple(float(t) for t in sim_s),
    )


def build_scene_html(
    log: RunLog,
    scenario,
    robot,
    path: Path | str,
    *,
    max_frames: int = MAX_FRAMES,
    playback_speed: float = 1.0,
) -> Path:
    """Write a standalone meshcat replay page (inline JS, no server, no network).

    While the replay plays, the page's top left corner shows the simulated time
    (interpolated between the keyframes from meshcat's animation clock).

    Args:
        log: The run.
        scenario: The scenario run.
        robot: The robot.
        path: HTML file to write (atomically).
        max_frames: Largest number of animation keyframes.
        playback_speed: Replay speed relative to real time.

    Returns:
        The HTML path.
    """
    window = RecordingWindow()
    vis = meshcat.Visualizer(window=window)
    summary = build_scene(
        vis, log, scenario, robot, max_frames=max_frames, playback_speed=playback_speed
    )
    manifest = {
        "scenario": log.scenario_name,
        "mode": log.mode,
        "info_aware": log.info_aware,
        "n_frames": summary.n_frames,
        "duration_s": summary.duration_s,
        "playback_speed": playback_speed,
        "objects": list(summary.paths),
    }
    start_s = float(log.t_s[log.valid_rows][0]) if log.valid_rows.any() else 0.0
    clock = {
        "clip_s": summary.keyframe_clip_s or (0.0,),
        "sim_s": summary.keyframe_sim_s or (start_s,),
    }
    return write_text_atomic(
        path, window.html(f"rattle6d replay: {log.scenario_name}", manifest, clock)
    )
