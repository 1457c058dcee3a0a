"""The one way a setting is declared: a dataclass field with its default and its range.

Every layer owns one frozen settings dataclass deriving from :class:`Settings`;
its fields are declared with :func:`setting`, which keeps the default, the
allowed range and the allowed choices next to each other. The same
declaration validates an object built in code (``NmpcSettings(dt_s=-1)``
raises), drives the scenario loader (which names the file and the key in its
errors) and generates the scenario reference; there is no second copy of a
default anywhere.

The field's meaning and unit are documented once, in the class docstring's
``Attributes:`` section (Google style), which :func:`field_docs` reads.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import MISSING, dataclass, field
from typing import Any

from rattle6d.exceptions import SettingsError

_META = "rattle6d"


@dataclass(frozen=True)
class Constraint:
    """Allowed values of one setting.

    Attributes:
        gt, ge, lt, le: Bounds of a number (or of every number of a sequence).
        choices: Allowed values (of a string, or of every item of a sequence).
        length: Allowed lengths of a sequence.
        keys: Allowed keys of a table (name = number).
        finite: Numbers must be finite (``inf`` is refused).
        nullable: ``None`` is an allowed value.
    """

    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple[Any, ...] | None = None
    length: tuple[int, ...] | None = None
    keys: tuple[str, ...] | None = None
    finite: bool = True
    nullable: bool = False

    def describe(self) -> str:
        """The allowed range in words (for errors and the scenario reference)."""
        parts = []
        for op, bound in ((">", self.gt), (">=", self.ge), ("<", self.lt), ("<=", self.le)):
            if bound is not None:
                parts.append(f"{op} {bound:g}")
        if self.choices is not None:
            parts.append("one of " + ", ".join(str(c) for c in self.choices))
        if self.length is not None:
            parts.append("length " + " or ".join(str(n) for n in self.length))
        if self.keys is not None:
            parts.append("keys among " + ", ".join(self.keys))
        if self.nullable:
            parts.append("or none")
        return ", ".join(parts)


def setting(
    default: Any = MISSING,
    *,
    factory: Callable[[], Any] | None = None,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    choices: Sequence[Any] | None = None,
    length: Sequence[int] | None = None,
    keys: Sequence[str] | None = None,
    finite: bool = True,
    nullable: bool = False,
) -> Any:
    """A settings field: its one default and what it allows.

    Args:
        default: The default value (immutable).
        factory: Builds the default instead (nested settings, dicts).
        gt: Exclusive lower bound of a number (or of each number of a sequence).
        ge: Inclusive lower bound.
        lt: Exclusive upper bound.
        le: Inclusive upper bound.
        choices: Allowed values.
        length: Allowed lengths of a sequence.
        keys: Allowed keys of a ``name = number`` table.
        finite: Refuse ``inf`` (NaN is always refused).
        nullable: Allow ``None``.
    """
    meta = {
        _META: Constraint(
            gt,
            ge,
            lt,
            le,
            tuple(choices) if choices is not None else None,
            tuple(length) if length is not None else None,
            tuple(keys) if keys is not None else None,
            finite,
            nullable,
        )
    }
    if factory is not None:
        return field(default_factory=factory, metadata=meta)
    return field(default=default, metadata=meta)


def constraint_of(f: dataclasses.Field) -> Constraint:
    """The :class:`Constraint` of a settings field (an empty one if undeclared)."""
    return f.metadata.get(_META, Constraint())


class Settings:
    """Base of every layer's frozen settings dataclass: fields validated on construction.

    Subclasses add cross-field checks in :meth:`check` (raise
    :class:`~rattle6d.exceptions.SettingsError` naming the field).
    """

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            check_value(f.name, getattr(self, f.name), constraint_of(f))
        self.check()

    def check(self) -> None:
        """Cross-field checks (none by default)."""


def check_value(key: str, value: Any, c: Constraint) -> None:
    """Raise :class:`SettingsError` unless ``value`` meets ``c``."""
    if value is None:
        if not c.nullable:
            raise SettingsError(key, "must be given (none is not allowed)", value)
        return
    if isinstance(value, Settings):
        return  # validated when it was built
    if isinstance(value, dict):
        for k, v in value.items():
            if c.keys is not None and k not in c.keys:
                raise SettingsError(
                    f"{key}.{k}", f"is not allowed here (allowed: {', '.join(c.keys)})"
                )
            _check_number(f"{key}.{k}", v, c)
        return
    if isinstance(value, tuple | list):
        if c.length is not None and len(value) not in c.length:
            raise SettingsError(key, f"must have length {' or '.join(map(str, c.length))}", value)
        for i, item in enumerate(value):
            if isinstance(item, tuple | list):
                for j, sub in enumerate(item):  # a table of rows: bounds apply to every number
                    _check_number(f"{key}[{i}][{j}]", sub, c)
            elif isinstance(item, int | float) and not isinstance(item, bool):
                _check_number(f"{key}[{i}]", item, c)
            elif c.choices is not None and item not in c.choices:
                allowed = ", ".join(map(str, c.choices))
                raise SettingsError(f"{key}[{i}]", f"must be one of {allowed}", item)
        return
    if isinstance(value, bool):
        return
    if isinstance(value, int | float):
        _check_number(key, value, c)
        if c.choices is not None and value not in c.choices:
            raise SettingsError(key, f"must be one of {', '.join(map(str, c.choices))}", value)
        return
    if c.choices is not None and value not in c.choices:
        raise SettingsError(key, f"must be one of {', '.join(map(str, c.choices))}", value)


def _check_number(key: str, value: Any, c: Constraint) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SettingsError(key, "must be a number", value)
    v = float(value)
    if math.isnan(v):
        raise SettingsError(key, "must be a number, not nan", value)
    if c.finite and math.isinf(v):
        raise SettingsError(key, "must be finite", value)
    if c.gt is not None and not v > c.gt:
        raise SettingsError(key, f"must be > {c.gt:g}", value)
    if c.ge is not None and not v >= c.ge:
        raise SettingsError(key, f"must be >= {c.ge:g}", value)
    if c.lt is not None and not v < c.lt:
        raise SettingsError(key, f"must be < {c.lt:g}", value)
    if c.le is not None and not v <= c.le:
        raise SettingsError(key, f"must be <= {c.le:g}", value)


_ATTR = re.compile(r"^\s{4,8}(\w+(?:,\s*\w+)*):\s*(.*)$")


def field_docs(cls: type) -> dict[str, str]:
    """Field descriptions from a class docstring's ``Attributes:`` section.

    A line ``a, b: text`` documents both ``a`` and ``b``; continuation lines are
    joined.
    """
    doc = cls.__doc__ or ""
    out: dict[str, str] = {}
    inside, current = False, None
    for line in doc.splitlines():
        if line.strip() == "Attributes:":
            inside = True
            continue
        if not inside:
            continue
        if line.strip() and not line.startswith(" "):
            break
        m = _ATTR.match(line)
        if m and len(line) - len(line.lstrip()) <= 8 and not line.startswith(" " * 12):
            current = [n.strip() for n in m.group(1).split(",")]
            for n in current:
                out[n] = m.group(2).strip()
        elif current and line.strip():
            for n in current:
                out[n] = (out[n] + " " + line.strip()).strip()
    return out
