"""``section.key=value`` overrides of a scenario document (``--set`` on the command line).

An override edits the parsed TOML document before it is validated, so an
overridden value is checked by exactly the rules of the file itself.
"""

from __future__ import annotations

import copy
import tomllib
from collections.abc import Iterable
from typing import Any

from rattle6d.exceptions import ScenarioError


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"local_planner.gamma.gamma0=15"`` -> ``(["local_planner", "gamma", "gamma0"], 15)``.

    The value is read as a TOML value (numbers, booleans, ``"strings"``, ``[lists]``,
    ``{ inline = tables }``); anything else is taken as a bare string.

    Raises:
        ScenarioError: No ``=``, or an empty key.
    """
    key, sep, raw = text.partition("=")
    path = [p.strip() for p in key.strip().split(".")]
    if not sep or not all(path):
        raise ScenarioError(
            f"override {text!r} must look like section.key=value (e.g. local_planner.dt_s=0.3)"
        )
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return path, value


def apply_overrides(document: dict[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """A copy of a scenario document with ``section.key=value`` overrides applied.

    Raises:
        ScenarioError: An override is malformed or descends into a non-table value.
    """
    out = copy.deepcopy(document)
    for text in overrides:
        path, value = parse_override(text)
        node = out
        for part in path[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise ScenarioError(f"override {text!r}: '{part}' is not a table in the scenario")
            node = child
        if path[-1] == "kind" and path[-2:-1] == ["gamma"] and node.get("kind") != value:
            _drop_other_kind_keys(node, value)
        node[path[-1]] = value
    return out


def _drop_other_kind_keys(gamma: dict[str, Any], kind: Any) -> None:
    """A schedule kind changed from the command line: the file's keys of its old kind go.

    Keys given by later overrides still count, and are checked against the new kind.
    """
    from rattle6d.planning.gamma import KIND_FIELDS

    if kind not in KIND_FIELDS:
        return  # the loader names the allowed kinds
    keep = {"kind", "gamma0", *KIND_FIELDS[kind]}
    for key in [k for k in gamma if k not in keep]:
        del gamma[key]
