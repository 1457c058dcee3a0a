"""The scenario reference (every key, type, unit, range, default), generated from the code.

The settings sections come straight from the layers' settings dataclasses (their
field declarations and docstrings), so the reference cannot drift from what the
loader accepts; ``docs/scenario-reference.md`` is this module's output, checked
by a test.
"""

from __future__ import annotations

import dataclasses
import math
import re
import typing
from typing import Any

from rattle6d.scenario.scenario import SECTIONS
from rattle6d.scenario.sections import NONE_TEXT, _hints, _split_optional
from rattle6d.settings import Settings, constraint_of, field_docs

#: The tables read by the scenario's own readers (robot, endpoints, world).
WORLD_TABLES = """\
## Robot and world

| key | type | meaning |
|---|---|---|
| `name` | string | scenario name (default: the file stem) |
| `description` | string | one line shown by `rattle6d scenarios` |
| `mode` | `granite` or `iss` | 3-DOF table (planar root) or 6-DOF free flight |
| `robot.urdf` | string | robot URDF: a shipped file name or a path relative to the scenario (default `astrobee.urdf`) |
| `robot.attachments` | list of strings | URDF fragments fixed to the robot, in order (carriage, payload) |
| `robot.payload` | string or integer | which attachment is the payload (its name or index); the rest is the robot proper |
| `robot.arm_configuration_rad` | table | grasp angle per arm joint [rad], within the URDF limits |
| `start.position_m` | 2 (granite) or 3 numbers | CM0 position [m] |
| `start.velocity_mps` | 2 or 3 numbers | CM0 velocity, world frame [m/s] (norm <= `limits.velocity_mps`) |
| `start.yaw_rad` / `start.attitude_quat_xyzw` | number / 4 numbers | attitude (exclusive; granite: about z only) |
| `start.angular_velocity_body_radps` | 3 numbers | body rate [rad/s] (granite: z only) |
| `goal.position_m` | 2 or 3 numbers | goal position [m] |
| `goal.tolerance_m` | number > 0 | accepted distance [m] (default 0.1) |
| `goal.yaw_rad` / `goal.attitude_quat_xyzw` | number / 4 numbers | goal attitude (optional) |
| `goal.attitude_tolerance_rad` | number in (0, pi] | accepted attitude error [rad] (default 0.1) |
| `[[world.keep_in]]`, `[[world.keep_out]]` | `min_m`, `max_m` (2 or 3 numbers) | axis-aligned zones [m] (granite: 2-D, 2 m tall) |
| `world.zone_files` | list of strings | NASA zone JSON files, relative to the scenario |
| `[[world.obstacles]]` | `type` (`box`, `sphere`, `ellipsoid`, `cylinder`), `center_m`, `rpy_rad`, `size_m` / `radius_m` / `radii_m` / `length_m`, `name` | fixed obstacles [m, rad] |
| `[world.random]` | `seed`, `density` (0, 0.9], `region_min_m`, `region_max_m`, `radius_range_m`, `shapes`, `robot_radius_m`, `endpoint_clearance_m`, `path_clearance_m`, `max_obstacles` | seeded random clutter |

Start and goal must lie inside the keep-in zones and outside every obstacle and
keep-out zone, for the robot's whole volume (with the global planner's margin).
"""


def _type_name(hint: Any) -> str:
    hint, optional = _split_optional(hint)
    origin = typing.get_origin(hint)
    if origin is typing.Literal:
        name = " or ".join(f"`{a}`" for a in typing.get_args(hint))
    elif origin is tuple:
        args = typing.get_args(hint)
        if args and args[-1] is Ellipsis:
            inner = args[0]
            if typing.get_origin(inner) is tuple:
                name = "list of [number, number]"
            else:
                name = "list of strings" if inner is str else "list of numbers"
        else:
            name = f"{len(args)} numbers"
    elif origin is dict:
        name = "table name = number"
    else:
        name = {float: "number", int: "integer", bool: "boolean", str: "string"}.get(
            hint, getattr(hint, "__name__", str(hint))
        )
    return f'{name} or `"{NONE_TEXT}"`' if optional else name


def _default_text(value: Any) -> str:
    if value is None:
        return NONE_TEXT
    if isinstance(value, float):
        return "inf" if math.isinf(value) else f"{value:g}"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple):
        return "[" + ", ".join(_default_text(v) for v in value) + "]" if value else "[]"
    if isinstance(value, dict):
        if not value:
            return "{}"
        return "{ " + ", ".join(f"{k} = {_default_text(v)}" for k, v in value.items()) + " }"
    return str(value)


def _unit(doc: str) -> str:
    """The unit a field's description ends with (``... [m/s].``), if any."""
    found = re.search(r"\[([^\]\[]+)\]\.?$", doc.strip())
    return found.group(1) if found else ""


def _markdown(doc: str) -> str:
    """A docstring fragment in Markdown (reST roles and double backquotes folded)."""
    doc = re.sub(r":\w+:`~?(?:[\w.]+\.)?([^`]+)`", r"`\1`", doc)
    return doc.replace("``", "`").replace("|", "\\|")


def _rows(cls: type, obj: Any, prefix: str, out: list[str], nested: list) -> None:
    docs, hints = field_docs(cls), _hints(cls)
    for f in dataclasses.fields(cls):
        value = getattr(obj, f.name)
        if isinstance(value, Settings):
            nested.append((type(value), value, f"{prefix}.{f.name}"))
            continue
        doc = docs.get(f.name, "")
        out.append(
            f"| `{f.name}` | {_type_name(hints[f.name])} | {_unit(doc)} | "
            f"{constraint_of(f).describe()} | `{_default_text(value)}` | {_markdown(doc)} |"
        )


def scenario_reference() -> str:
    """The reference as Markdown."""
    lines = [
        "# Scenario reference",
        "",
        "Generated from the settings classes by `python tools/scenario_reference.py`;",
        "`tests/scenario/test_reference.py` fails when this file and the code drift apart.",
        "Keys override with `--set section.key=value` on `run`, `plan` and `compare`.",
        "A key left out takes the default shown (the layer's own; `limits` takes",
        "its speed limits from `flight_mode`).",
        "",
        WORLD_TABLES,
    ]
    todo = [(cls, cls(), key) for key, cls in SECTIONS.items()]
    while todo:
        cls, obj, key = todo.pop(0)
        lines += [f"## `[{key}]`", "", (cls.__doc__ or "").strip().splitlines()[0], ""]
        lines += [
            "| key | type | unit | allowed | default | meaning |",
            "|---|---|---|---|---|---|",
        ]
        nested: list = []
        _rows(cls, obj, key, lines, nested)
        lines.append("")
        todo[0:0] = nested
    return "\n".join(lines).rstrip() + "\n"
