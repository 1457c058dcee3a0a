"""Read a settings section of a scenario into the layer's own settings dataclass.

The reader knows nothing of any particular layer: it walks the dataclass's
fields (types and :func:`rattle6d.settings.setting` declarations), converts
each TOML value to the field's type, builds the object from the layer's
defaults and turns every :class:`~rattle6d.exceptions.SettingsError` into a
:class:`~rattle6d.exceptions.ScenarioError` naming the file and the dotted key.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from functools import cache
from typing import Any, Literal

from rattle6d.exceptions import ScenarioError, SettingsError
from rattle6d.scenario._table import Table
from rattle6d.settings import Settings

#: The TOML spelling of ``None`` for settings that allow it.
NONE_TEXT = "none"


@cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _split_optional(hint: Any) -> tuple[Any, bool]:
    """``(T, True)`` for ``T | None``, else ``(hint, False)``."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(hint)) == 2:
            return args[0], True
    return hint, False


def parse_settings(cls: type, table: Table, base: Any, ctx: Any) -> Any:
    """Build ``cls`` from ``base`` with the keys a scenario table gives.

    Args:
        cls: A :class:`~rattle6d.settings.Settings` dataclass.
        table: The scenario table (every key must be a field).
        base: The object whose values the keys replace (the defaults, usually).
        ctx: Scenario context; ``ctx.readers[(cls, name)]`` reads a field the generic
            reader cannot (``(table, key, ctx) -> value``).

    Raises:
        ScenarioError: An unknown key, a value of the wrong type, or one outside its
            allowed range (file and dotted key named).
    """
    hints = _hints(cls)
    given: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if not table.has(f.name):
            continue
        reader = ctx.readers.get((cls, f.name))
        if reader is not None:
            given[f.name] = reader(table, f.name, ctx)
            continue
        hint, optional = _split_optional(hints[f.name])
        raw = table.raw(f.name)
        if optional and raw == NONE_TEXT:
            given[f.name] = None
        elif isinstance(hint, type) and issubclass(hint, Settings):
            sub = table.table(f.name)
            given[f.name] = parse_settings(hint, sub, getattr(base, f.name), ctx)
        else:
            given[f.name] = _convert(table, f.name, hint, optional)
    table.finish(allowed=[f.name for f in dataclasses.fields(cls)])
    try:
        out = dataclasses.replace(base, **given)
    except SettingsError as err:
        raise table.error(err.key, err.what, _shown(err)) from None
    allowed = getattr(out, "allowed_keys", None)
    if allowed is not None:
        extra = sorted(set(table.data) - set(allowed()))
        if extra:
            raise table.error(extra[0], f"does not apply here (allowed: {', '.join(allowed())})")
    return out


def _shown(err: SettingsError) -> Any:
    return None if err.value is SettingsError._NO_VALUE else err.value


def _number(value: Any, fail) -> float:
    """A TOML number as a float (ranges and finiteness are checked by the field)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise fail("must be a number")
    return float(value)


def _convert(table: Table, key: str, hint: Any, optional: bool) -> Any:
    """The TOML value of ``key`` as a ``hint`` (types only; ranges are the field's)."""
    raw = table.raw(key)
    none = f' or "{NONE_TEXT}"' if optional else ""
    origin = typing.get_origin(hint)
    if hint is bool:
        if not isinstance(raw, bool):
            raise table.error(key, f"must be true or false{none}", raw)
        return raw
    if hint is int:
        if isinstance(raw, bool) or not isinstance(raw, int):
            raise table.error(key, f"must be an integer{none}", raw)
        return raw
    if hint is float:
        return _number(raw, lambda what: table.error(key, what + none, raw))
    if hint is str or origin is Literal:
        if not isinstance(raw, str):
            raise table.error(key, f"must be a string{none}", raw)
        return raw
    if origin is tuple:
        if not isinstance(raw, list):
            raise table.error(key, f"must be a list{none}", raw)
        item = typing.get_args(hint)[0]
        if item is str:
            if not all(isinstance(v, str) for v in raw):
                raise table.error(key, "must be a list of strings", raw)
            return tuple(raw)
        if typing.get_origin(item) is tuple:  # rows of numbers, e.g. [[start, duration], ...]
            if not all(isinstance(v, list) for v in raw):
                raise table.error(key, "must be a list of lists of numbers", raw)
            return tuple(
                tuple(
                    _number(x, lambda what, i=i, j=j, x=x: table.error(f"{key}[{i}][{j}]", what, x))
                    for j, x in enumerate(row)
                )
                for i, row in enumerate(raw)
            )
        return tuple(
            _number(v, lambda what, i=i, v=v: table.error(f"{key}[{i}]", what, v))
            for i, v in enumerate(raw)
        )
    if origin is dict:
        if not isinstance(raw, dict):
            raise table.error(key, f"must be a table of name = number{none}", raw)
        return {
            str(k): _number(v, lambda what, k=k, v=v: table.error(f"{key}.{k}", what, v))
            for k, v in raw.items()
        }
    raise ScenarioError(f"{table.source}: {table.key(key)} cannot be read from a scenario")
