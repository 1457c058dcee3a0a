"""Read a scenario TOML file into a validated :class:`~rattle6d.scenario.scenario.Scenario`.

The robot and world tables are read by :mod:`rattle6d.scenario.world_tables`;
every settings section is read straight into its layer's settings class by
:func:`rattle6d.scenario.sections.parse_settings`, so the defaults are the
layer's own. Every error names the file, the dotted key and what is allowed,
e.g. ``scenarios/x.toml: world.obstacles[2].radius_m must be > 0, got -0.1``.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path
from typing import Any

from rattle6d.exceptions import ScenarioError, SettingsError
from rattle6d.loop.settings import MAX_RUN_S, ObstacleEvent, RunSettings
from rattle6d.model.limits import FLIGHT_MODES, Limits
from rattle6d.model.mode import MODES, mode_spec
from rattle6d.model.spec import RobotSpec
from rattle6d.planning.global_settings import GlobalPlannerSettings
from rattle6d.resources import scenario_path
from rattle6d.scenario._table import Table
from rattle6d.scenario.overrides import apply_overrides
from rattle6d.scenario.scenario import SECTIONS, Scenario
from rattle6d.scenario.sections import parse_settings
from rattle6d.scenario.world_tables import (
    ScenarioContext,
    read_goal,
    read_robot,
    read_start,
    read_world,
)
from rattle6d.sim.settings import PayloadChange, SimulatorSettings
from rattle6d.world.clutter import generate_obstacles


def load_scenario(path: Path | str, overrides: Iterable[str] = ()) -> Scenario:
    """Read and validate a scenario file.

    Args:
        path: TOML file, or the name of a shipped scenario (``"granite_payload"``).
        overrides: ``section.key=value`` edits applied before validation
            (:mod:`rattle6d.scenario.overrides`).

    Returns:
        The scenario (random obstacles generated, URDF paths absolute).

    Raises:
        ScenarioError: The file is missing, not TOML, or any field is invalid.
    """
    path = scenario_path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ScenarioError(f"{path}: scenario file not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ScenarioError(f"{path}: cannot read scenario file ({err})") from None
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"{path}: not valid TOML ({err})") from None
    scenario = parse_scenario(apply_overrides(data, overrides), path)
    return replace(scenario, overrides=tuple(overrides))


def parse_scenario(data: dict[str, Any], source: Path | str) -> Scenario:
    """Validate a parsed TOML document.

    Args:
        data: The document.
        source: File it came from (relative paths inside are resolved against its folder).

    Returns:
        The scenario.
    """
    source = Path(source)
    top = Table(data, source)
    mode = mode_spec(top.string("mode", choices=tuple(MODES)))
    ctx = ScenarioContext(mode, source, READERS)
    ctx.robot = read_robot(top.table("robot"), mode, source)
    start = read_start(top.table("start", required=True), mode)
    goal = read_goal(top.table("goal", required=True), mode)
    world = read_world(
        top.table("world", required=True), mode, source, start.position_m, goal.position_m
    )
    sections = {}
    for key, cls in SECTIONS.items():
        table = top.table(key)
        base = cls()
        flight_mode = table.data.get("flight_mode")
        if cls is Limits and isinstance(flight_mode, str) and flight_mode in FLIGHT_MODES:
            base = Limits.for_flight_mode(table.data["flight_mode"])  # its speeds by default
        sections[key] = parse_settings(cls, table, base, ctx)
    scenario = Scenario(
        name=top.string("name", source.stem),
        mode=mode,
        robot=ctx.robot,
        start=start,
        goal=goal,
        world=world,
        description=top.string("description", ""),
        source=source.resolve(),
        **sections,
    )
    top.finish()
    check_scenario(scenario, source)
    return scenario


def with_clutter_seed(scenario: Scenario, seed: int) -> Scenario:
    """The scenario with its random obstacles regenerated from another seed.

    Args:
        scenario: A scenario whose world has a ``random`` generator.
        seed: New generator seed.

    Returns:
        A new scenario (fixed obstacles kept, random ones redrawn).
    """
    spec = scenario.world.random
    if spec is None:
        raise ScenarioError(f"{scenario.source}: world.random is not set; cannot reseed")
    n_random = sum(1 for o in scenario.world.obstacles if o.name.startswith("clutter"))
    fixed = scenario.world.obstacles[: len(scenario.world.obstacles) - n_random]
    spec = dataclasses.replace(spec, seed=seed)
    obstacles = fixed + generate_obstacles(
        spec, scenario.start.position_m, scenario.goal.position_m
    )
    world = dataclasses.replace(scenario.world, obstacles=obstacles, random=spec)
    return dataclasses.replace(scenario, world=world, name=f"{scenario.name}@{seed}")


# -- fields the generic section reader cannot read --------------------------------------


def _bounds(t: Table, key: str, ctx: ScenarioContext):
    """Planner bounds: 2-D on the table (z = 0), 3-D on the ISS."""
    return ctx.point(t, key, planar_zero=False, z_value=0.0)


def _payload_changes(t: Table, key: str, ctx: ScenarioContext) -> tuple[PayloadChange, ...]:
    """``[[simulator.payload_changes]]``: ``time_s`` and the new ``payload`` ('' releases)."""
    changes, spec = [], ctx.robot
    for e in sorted(t.tables(key), key=lambda e: e.data.get("time_s", 0.0)):
        time_s = e.number("time_s", ge=0.0, le=MAX_RUN_S)
        name = e.string("payload")
        urdf = ctx.urdf(e, "payload") if name else None
        e.finish()
        spec = _with_payload(spec, urdf)
        changes.append(PayloadChange(time_s, spec))
    return tuple(changes)


def _with_payload(spec: RobotSpec, urdf: Path | None) -> RobotSpec:
    """The spec with ``urdf`` as its payload (``None`` releases it)."""
    own = tuple(p for i, p in enumerate(spec.attachments) if i != spec.payload)
    if urdf is None:
        return replace(spec, attachments=own, payload=None)
    return replace(spec, attachments=(*own, urdf), payload=len(own))


def _obstacle_events(t: Table, key: str, ctx: ScenarioContext) -> tuple[ObstacleEvent, ...]:
    events = []
    for e in t.tables(key):
        time_s = e.number("time_s", ge=0.0, le=MAX_RUN_S)
        events.append(ObstacleEvent(time_s, ctx.obstacle(e.table("obstacle", required=True))))
        e.finish()
    return tuple(sorted(events, key=lambda ev: ev.time_s))


def _check_robot_at_endpoints(s: Scenario, source: Path) -> None:
    """The robot's volume (with the planner's margin) is free at start and goal.

    Loads the robot (so a bad URDF or a non-physical initial guess is refused
    here too) and asks the global planner's own state check.
    """
    from rattle6d.dynamics.state import rotation_from_quat_xyzw
    from rattle6d.exceptions import ParameterError, URDFError
    from rattle6d.model.robot import load_robot
    from rattle6d.planning.kinorrt import KinoPlanner

    try:
        robot = load_robot(s.robot)
    except URDFError as err:
        raise ScenarioError(f"{source}: robot: {err}") from None
    try:
        mass = s.estimator.initial_body(robot.robot_parameters).mass_kg
    except ParameterError as err:
        raise ScenarioError(
            f"{source}: estimator.initial_guess is not a physical body: {err}"
        ) from None
    planner = KinoPlanner(
        s.world,
        robot.collision_parts,
        s.mode,
        s.limits,
        s.global_planner,
        mass,
        rotation_from_quat_xyzw(s.start.attitude_quat_xyzw),
        z_plane_m=s.start.position_m[2],
    )
    for key, p, v in (
        ("start.position_m", s.start.position_m, s.start.velocity_mps),
        ("goal.position_m", s.goal.position_m, (0.0, 0.0, 0.0)),
    ):
        why = planner.state_error(p, v)
        if why is not None:
            shown = [round(x, 6) for x in p[: s.mode.n_lin]]
            raise ScenarioError(f"{source}: {key} {shown}: {why}")


READERS = {
    (GlobalPlannerSettings, "bounds_min_m"): _bounds,
    (GlobalPlannerSettings, "bounds_max_m"): _bounds,
    (SimulatorSettings, "payload_changes"): _payload_changes,
    (RunSettings, "obstacle_events"): _obstacle_events,
}


# -- checks across sections ---------------------------------------------------------------


def check_scenario(s: Scenario, source: Path) -> None:
    """Refuse what no single section can see: endpoints, rates, horizons.

    Start and goal must lie inside the keep-in zones, outside every obstacle and
    inside the planner bounds; the start within the speed limits; the controller
    at most as fast as the simulator; the local replan no faster than control.
    """
    dim = s.mode.n_lin
    try:
        s.estimator.check_mode(s.mode)
    except SettingsError as err:
        raise ScenarioError(f"{source}: estimator.{err}") from None
    planner = s.global_planner
    lo, hi = planner.bounds_min_m, planner.bounds_max_m
    if (
        lo is not None
        and hi is not None
        and not all(b > a for a, b in zip(lo[:dim], hi[:dim], strict=True))
    ):
        raise ScenarioError(
            f"{source}: global_planner.bounds_max_m must be above bounds_min_m on every "
            f"axis, got {list(lo[:dim])} .. {list(hi[:dim])}"
        )
    for key, p in (
        ("start.position_m", s.start.position_m),
        ("goal.position_m", s.goal.position_m),
    ):
        shown = [round(x, 6) for x in p[:dim]]
        if not s.world.point_in_keep_in(p):
            raise ScenarioError(f"{source}: {key} must lie inside the keep-in zones, got {shown}")
        blocker = s.world.point_blocked_by(p)
        if blocker is not None:
            raise ScenarioError(f"{source}: {key} must be free, got {shown} inside world.{blocker}")
        if (
            lo is not None
            and hi is not None
            and not all(a <= x <= b for a, b, x in zip(lo[:dim], hi[:dim], p[:dim], strict=True))
        ):
            raise ScenarioError(
                f"{source}: {key} must lie inside global_planner.bounds_min_m .. bounds_max_m, "
                f"got {shown}"
            )
    lim = s.limits
    speed = math.sqrt(sum(v * v for v in s.start.velocity_mps))
    if speed > lim.velocity_mps:
        raise ScenarioError(
            f"{source}: start.velocity_mps must have a norm <= "
            f"limits.velocity_mps = {lim.velocity_mps:g}, got {speed:g}"
        )
    rate = math.sqrt(sum(w * w for w in s.start.angular_velocity_body_radps))
    if rate > lim.angular_rate_radps:
        raise ScenarioError(
            f"{source}: start.angular_velocity_body_radps must have a norm <= "
            f"limits.angular_rate_radps = {lim.angular_rate_radps:g}, got {rate:g}"
        )
    _check_robot_at_endpoints(s, source)
    steps = s.simulator.rate_hz / s.controller.rate_hz
    if not (steps >= 1 and abs(steps - round(steps)) < 1e-9):
        raise ScenarioError(
            f"{source}: controller.rate_hz must divide simulator.rate_hz = "
            f"{s.simulator.rate_hz:g} Hz (a whole number of simulator steps per control "
            f"period), got {s.controller.rate_hz:g}"
        )
    if s.local_planner.replan_period_s < s.controller.period_s:
        raise ScenarioError(
            f"{source}: local_planner.replan_period_s must be >= the control period "
            f"{s.controller.period_s:g} s, got {s.local_planner.replan_period_s:g}"
        )
