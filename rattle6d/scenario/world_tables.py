"""Scenario tables that describe the robot and its world: robot, start, goal, world.

Positions are 2-D or 3-D by mode (granite: the table plane, z = 0); every error
names the file, the dotted key and what is allowed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rattle6d.model.mode import ModeSpec
from rattle6d.model.spec import URDF_DIR, RobotSpec
from rattle6d.resources import scenarios_dir
from rattle6d.scenario._table import Table
from rattle6d.world.clutter import generate_obstacles
from rattle6d.world.endpoints import Goal, StartState
from rattle6d.world.geometry import (
    AlignedBox,
    BoxObstacle,
    CylinderObstacle,
    EllipsoidObstacle,
    Obstacle,
    RandomObstacles,
    SphereObstacle,
    World,
)
from rattle6d.world.zones import load_zone_file

#: Vertical half extent given to 2-D (granite) zones and obstacles [m].
GRANITE_HALF_HEIGHT_M = 1.0
#: Largest side of a random-clutter region [m] and largest clutter length (obstacle
#: radius, robot radius, clearances) [m]: bounds on the work of the generator.
MAX_CLUTTER_SIDE_M = 10.0
MAX_CLUTTER_LENGTH_M = 1.0


@dataclass
class ScenarioContext:
    """What the readers of one scenario file share.

    Attributes:
        mode: The scenario's mode.
        source: The scenario file (relative paths resolve against its folder).
        readers: Readers of settings fields the generic section reader cannot read,
            by ``(settings class, field name)``: ``(table, key, ctx) -> value``.
        robot: The robot spec, once read.
    """

    mode: ModeSpec
    source: Path
    readers: dict = field(default_factory=dict)
    robot: RobotSpec | None = None

    def point(
        self,
        t: Table,
        key: str,
        default=None,
        *,
        planar_zero: bool = True,
        z_value: float | None = None,
    ):
        """A position: 2 or 3 numbers on the table (z = 0 or ``z_value``), 3 on the ISS."""
        v = _point(t, key, self.mode, default, planar_zero=planar_zero)
        if z_value is not None and self.mode.planar:
            v = (v[0], v[1], z_value)
        return v

    def obstacle(self, t: Table) -> Obstacle:
        """An obstacle table."""
        return _obstacle(t, self.mode)

    def urdf(self, t: Table, key: str, value: Any = None) -> Path:
        """A URDF file: a name in the shipped ``urdf/`` folder or a path, made absolute."""
        return _resolve_urdf(t, key, self.source, value)


def _resolve_urdf(t: Table, key: str, source: Path, value: Any = None) -> Path:
    value = t.raw(key) if value is None else value
    if not isinstance(value, str) or not value or "\x00" in value:
        raise t.error(
            key,
            "must be a URDF file name (in urdf/) or a path relative to the scenario file",
            value,
        )
    candidates = [URDF_DIR / value] if "/" not in value else []
    candidates.append((source.parent / value).resolve())
    for c in candidates:
        if c.is_file():
            return c
    raise t.error(key, f"names no URDF file (looked in {URDF_DIR} and {source.parent})", value)


def read_robot(t: Table, mode: ModeSpec, source: Path) -> RobotSpec:
    """``[robot]``: URDF, attachments (resolved to absolute paths), payload, arm pose."""
    urdf = _resolve_urdf(t, "urdf", source, t.raw("urdf", "astrobee.urdf"))
    names = t.raw("attachments", [])
    if not isinstance(names, list):
        raise t.error("attachments", "must be a list of URDF file names", names)
    attachments = tuple(
        _resolve_urdf(t, f"attachments[{i}]", source, v) for i, v in enumerate(names)
    )
    payload_raw = t.raw("payload", None)
    payload: int | None
    if payload_raw is None or payload_raw == "":
        payload = None
    elif isinstance(payload_raw, str):
        if payload_raw not in names:
            raise t.error(
                "payload",
                f"must be one of the attachments ({', '.join(names)}) or an index",
                payload_raw,
            )
        payload = names.index(payload_raw)
    elif (
        isinstance(payload_raw, int)
        and not isinstance(payload_raw, bool)
        and 0 <= payload_raw < len(names)
    ):
        payload = payload_raw
    else:
        raise t.error(
            "payload",
            f"must be an attachment name or an index in [0, {len(names) - 1}]",
            payload_raw,
        )
    arm = t.raw("arm_configuration_rad", {})
    if not isinstance(arm, dict) or not all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
        for v in arm.values()
    ):
        raise t.error("arm_configuration_rad", "must be a table joint name = angle [rad]", arm)
    t.finish()
    return RobotSpec(
        urdf=urdf,
        attachments=attachments,
        payload=payload,
        mode=mode,  # type: ignore[arg-type]
        arm_configuration_rad={k: float(v) for k, v in arm.items()},
    )


def _point(t: Table, key: str, mode: ModeSpec, default=None, *, planar_zero: bool = True):
    v = t.vector(key, default, lengths=(2, 3) if mode.planar else (3,))
    if mode.planar:
        if len(v) == 3 and planar_zero and v[2] != 0.0:
            raise t.error(key, "must have z = 0 in granite mode (table plane)", list(v))
        v = (v[0], v[1], v[2] if len(v) == 3 else 0.0)
    return v


def _attitude(t: Table, mode: ModeSpec, required: bool) -> tuple[float, float, float, float] | None:
    if t.has("yaw_rad") and t.has("attitude_quat_xyzw"):
        raise t.error("yaw_rad", "and attitude_quat_xyzw are exclusive: give one")
    if t.has("yaw_rad"):
        yaw = t.number("yaw_rad")
        return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    if t.has("attitude_quat_xyzw"):
        q = t.vector("attitude_quat_xyzw", lengths=(4,))
        n = math.sqrt(sum(x * x for x in q))
        if abs(n - 1.0) > 1e-3:
            raise t.error("attitude_quat_xyzw", "must be a unit quaternion (x, y, z, w)", list(q))
        q = tuple(x / n for x in q)
        if mode.planar and (abs(q[0]) > 1e-9 or abs(q[1]) > 1e-9):
            raise t.error(
                "attitude_quat_xyzw", "must be a rotation about z in granite mode", list(q)
            )
        return q  # type: ignore[return-value]
    return (0.0, 0.0, 0.0, 1.0) if required else None


def read_start(t: Table, mode: ModeSpec) -> StartState:
    """``[start]``: position, velocity, attitude and rate of CM0."""
    s = StartState(
        position_m=_point(t, "position_m", mode),
        velocity_mps=_point(t, "velocity_mps", mode, [0.0, 0.0, 0.0]),
        attitude_quat_xyzw=_attitude(t, mode, True),  # type: ignore[arg-type]
        angular_velocity_body_radps=t.vector("angular_velocity_body_radps", [0.0, 0.0, 0.0]),
    )
    if mode.planar and any(s.angular_velocity_body_radps[:2]):
        raise t.error(
            "angular_velocity_body_radps",
            "must be about z only in granite mode",
            list(s.angular_velocity_body_radps),
        )
    t.finish()
    return s


def read_goal(t: Table, mode: ModeSpec) -> Goal:
    """``[goal]``: position, tolerance and optional attitude."""
    g = Goal(
        position_m=_point(t, "position_m", mode),
        tolerance_m=t.number("tolerance_m", 0.1, gt=0.0),
        attitude_quat_xyzw=_attitude(t, mode, False),
        attitude_tolerance_rad=t.number("attitude_tolerance_rad", 0.1, gt=0.0, le=math.pi),
    )
    t.finish()
    return g


def _box_zone(t: Table, mode: ModeSpec) -> AlignedBox:
    lo = _point(t, "min_m", mode, planar_zero=False)
    hi = _point(t, "max_m", mode, planar_zero=False)
    if mode.planar:
        if len(t.data["min_m"]) == 2:
            lo = (lo[0], lo[1], -GRANITE_HALF_HEIGHT_M)
        if len(t.data["max_m"]) == 2:
            hi = (hi[0], hi[1], GRANITE_HALF_HEIGHT_M)
    for i in range(3):
        if not hi[i] > lo[i]:
            raise t.error(
                "max_m", f"must be above min_m on every axis (axis {i}: {hi[i]:g} <= {lo[i]:g})"
            )
    t.finish()
    return AlignedBox(lo, hi)


def _obstacle(t: Table, mode: ModeSpec) -> Obstacle:
    kind = t.string("type", choices=("box", "sphere", "ellipsoid", "cylinder"))
    center = _point(t, "center_m", mode, planar_zero=False)
    rpy = t.vector("rpy_rad", [0.0, 0.0, 0.0])
    name = t.string("name", "")
    h = GRANITE_HALF_HEIGHT_M
    obs: Obstacle
    if kind == "box":
        size = t.vector("size_m", lengths=(2, 3) if mode.planar else (3,), gt=0.0)
        obs = BoxObstacle(center, rpy, size if len(size) == 3 else (*size, 2 * h), name)
    elif kind == "sphere":
        obs = SphereObstacle(center, rpy, t.number("radius_m", gt=0.0), name)
    elif kind == "ellipsoid":
        radii = t.vector("radii_m", lengths=(2, 3) if mode.planar else (3,), gt=0.0)
        obs = EllipsoidObstacle(center, rpy, radii if len(radii) == 3 else (*radii, h), name)
    else:
        obs = CylinderObstacle(
            center, rpy, t.number("radius_m", gt=0.0), t.number("length_m", 2 * h, gt=0.0), name
        )
    t.finish()
    return obs


def _random(t: Table, mode: ModeSpec) -> RandomObstacles:
    d = RandomObstacles()
    region_min = _point(t, "region_min_m", mode, planar_zero=False)
    region_max = _point(t, "region_max_m", mode, planar_zero=False)
    if not all(b > a for a, b in zip(region_min[:2], region_max[:2], strict=True)):
        raise t.error("region_max_m", "must be above region_min_m in x and y")
    if not all(
        b - a <= MAX_CLUTTER_SIDE_M for a, b in zip(region_min[:2], region_max[:2], strict=True)
    ):
        raise t.error(
            "region_max_m",
            f"must be within {MAX_CLUTTER_SIDE_M:g} m of region_min_m in x and y "
            "(the density is measured on a 2 cm grid)",
        )
    rr = t.vector("radius_range_m", list(d.radius_range_m), lengths=(2,), gt=0.0)
    if rr[1] > MAX_CLUTTER_LENGTH_M:
        raise t.error("radius_range_m", f"must be <= {MAX_CLUTTER_LENGTH_M:g} m", list(rr))
    if rr[1] < rr[0]:
        raise t.error("radius_range_m", "must be [min, max] with min <= max", list(rr))
    shapes = t.raw("shapes", list(d.shapes))
    if (
        not isinstance(shapes, list)
        or not shapes
        or not all(s in ("cylinder", "box") for s in shapes)
    ):
        raise t.error("shapes", "must be a non-empty list of cylinder, box", shapes)
    spec = RandomObstacles(
        seed=t.integer("seed", 0, ge=0, le=2**31 - 1),
        density=t.number("density", d.density, gt=0.0, le=0.9),
        region_min_m=region_min,
        region_max_m=region_max,
        radius_range_m=rr,  # type: ignore[arg-type]
        shapes=tuple(shapes),
        robot_radius_m=t.number(
            "robot_radius_m", d.robot_radius_m, ge=0.0, le=MAX_CLUTTER_LENGTH_M
        ),
        endpoint_clearance_m=t.number(
            "endpoint_clearance_m", d.endpoint_clearance_m, ge=0.0, le=MAX_CLUTTER_LENGTH_M
        ),
        path_clearance_m=t.number(
            "path_clearance_m", d.path_clearance_m, ge=0.0, le=MAX_CLUTTER_LENGTH_M
        ),
        max_obstacles=t.integer("max_obstacles", d.max_obstacles, ge=1, le=1000),
    )
    t.finish()
    return spec


def read_world(t: Table, mode: ModeSpec, source: Path, start, goal) -> World:
    """``[world]``: keep-in / keep-out boxes, NASA zone files, obstacles, clutter."""
    keep_in = [_box_zone(b, mode) for b in t.tables("keep_in")]
    keep_out = [_box_zone(b, mode) for b in t.tables("keep_out")]
    files = t.raw("zone_files", [])
    if not isinstance(files, list) or not all(
        isinstance(f, str) and "\x00" not in f for f in files
    ):
        raise t.error(
            "zone_files", "must be a list of paths (relative to the scenario file)", files
        )
    for i, rel in enumerate(files):
        # The scenario's own folder first, then the shipped NASA zone files.
        candidates = [(source.parent / rel).resolve(), (scenarios_dir() / rel).resolve()]
        path = next((c for c in candidates if c.is_file()), None)
        if path is None:
            raise t.error(
                f"zone_files[{i}]",
                f"names no file (looked for {candidates[0]} and {candidates[1]})",
                rel,
            )
        zf = load_zone_file(path)
        (keep_in if zf.safe else keep_out).extend(zf.boxes)
    if not keep_in:
        raise t.error("keep_in", "must hold at least one box (or come from zone_files)")
    obstacles = [_obstacle(o, mode) for o in t.tables("obstacles")]
    random = _random(t.table("random"), mode) if t.has("random") else None
    t.finish()
    if random is not None:
        obstacles.extend(generate_obstacles(random, start, goal))
    return World(
        keep_in=tuple(keep_in),
        keep_out=tuple(keep_out),
        obstacles=tuple(obstacles),
        random=random,
        zone_files=tuple(files),
    )
