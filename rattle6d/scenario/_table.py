"""Strict reader of one TOML table: typed getters, file/key-named errors, no unknown keys."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from rattle6d.exceptions import ScenarioError


class Table:
    """A TOML table being read: every key must be consumed, every value checked.

    Args:
        data: The parsed table.
        source: File the table comes from (named in every error).
        prefix: Dotted key of the table inside the file (``""`` at top level).
    """

    def __init__(self, data: dict[str, Any], source: Path | str, prefix: str = "") -> None:
        if not isinstance(data, dict):
            raise ScenarioError(f"{source}: {prefix or 'file'} must be a table, got {data!r}")
        self.data = data
        self.source = source
        self.prefix = prefix
        self._used: set[str] = set()

    # -- errors -------------------------------------------------------------------------
    def key(self, name: str) -> str:
        """Dotted name of ``name`` inside this table."""
        return f"{self.prefix}.{name}" if self.prefix else name

    def error(self, name: str, what: str, value: Any = None) -> ScenarioError:
        """Build the error for key ``name``: ``file: key what, got value``."""
        got = "" if value is None else f", got {value!r}"
        return ScenarioError(f"{self.source}: {self.key(name)} {what}{got}")

    # -- access -------------------------------------------------------------------------
    def has(self, name: str) -> bool:
        """Whether ``name`` is present."""
        return name in self.data

    def raw(self, name: str, default: Any = None) -> Any:
        """The raw value of ``name`` (marked as used), or ``default``."""
        self._used.add(name)
        return self.data.get(name, default)

    def table(self, name: str, *, required: bool = False) -> Table:
        """Sub-table ``name`` (an empty one if absent and not required)."""
        if name not in self.data:
            if required:
                raise self.error(name, "is required (a table)")
            self._used.add(name)
            return Table({}, self.source, self.key(name))
        value = self.raw(name)
        if not isinstance(value, dict):
            raise self.error(name, "must be a table", value)
        return Table(value, self.source, self.key(name))

    def tables(self, name: str) -> list[Table]:
        """Array of tables ``name`` (empty if absent)."""
        value = self.raw(name, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(name, "must be an array of tables", value)
        return [Table(v, self.source, f"{self.key(name)}[{i}]") for i, v in enumerate(value)]

    def string(
        self, name: str, default: str | None = None, choices: Iterable[str] | None = None
    ) -> str:
        """A string, optionally one of ``choices``."""
        value = self._required(name, default)
        if not isinstance(value, str):
            raise self.error(name, "must be a string", value)
        if choices is not None:
            choices = tuple(choices)
            if value not in choices:
                raise self.error(name, f"must be one of {', '.join(choices)}", value)
        return value

    def boolean(self, name: str, default: bool | None = None) -> bool:
        """A boolean."""
        value = self._required(name, default)
        if not isinstance(value, bool):
            raise self.error(name, "must be true or false", value)
        return value

    def integer(
        self, name: str, default: int | None = None, *, ge: int | None = None, le: int | None = None
    ) -> int:
        """An integer within ``[ge, le]``."""
        value = self._required(name, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, "must be an integer", value)
        if ge is not None and value < ge:
            raise self.error(name, f"must be >= {ge}", value)
        if le is not None and value > le:
            raise self.error(name, f"must be <= {le}", value)
        return value

    def number(
        self,
        name: str,
        default: float | None = None,
        *,
        gt: float | None = None,
        ge: float | None = None,
        le: float | None = None,
        lt: float | None = None,
    ) -> float:
        """A finite real number within the given bounds."""
        value = self._required(name, default)
        return check_number(
            value, lambda what: self.error(name, what, value), gt=gt, ge=ge, le=le, lt=lt
        )

    def vector(
        self,
        name: str,
        default: Sequence[float] | None = None,
        *,
        lengths: Sequence[int] = (3,),
        gt: float | None = None,
        ge: float | None = None,
    ) -> tuple[float, ...]:
        """A list of numbers whose length is one of ``lengths``."""
        value = self._required(name, default)
        if not isinstance(value, list | tuple) or len(value) not in lengths:
            allowed = (
                f"{min(lengths)} to {max(lengths)}"
                if isinstance(lengths, range)
                else " or ".join(str(n) for n in lengths)
            )
            raise self.error(name, f"must be a list of {allowed} numbers", value)
        out = []
        for i, item in enumerate(value):
            out.append(
                check_number(
                    item,
                    lambda what, i=i, v=item: ScenarioError(
                        f"{self.source}: {self.key(name)}[{i}] {what}, got {v!r}"
                    ),
                    gt=gt,
                    ge=ge,
                )
            )
        return tuple(out)

    def finish(self, allowed: Iterable[str] | None = None) -> None:
        """Refuse keys that were never read (``allowed``: the keys to name as allowed)."""
        unknown = sorted(set(self.data) - self._used)
        if unknown:
            allowed = ", ".join(sorted(self._used if allowed is None else allowed)) or "none"
            raise ScenarioError(
                f"{self.source}: unknown key {self.key(unknown[0])!r} (allowed here: {allowed})"
            )

    def _required(self, name: str, default: Any) -> Any:
        if name not in self.data and default is None:
            raise self.error(name, "is required")
        return self.raw(name, default)


def check_number(
    value: Any,
    fail,
    *,
    gt: float | None = None,
    ge: float | None = None,
    le: float | None = None,
    lt: float | None = None,
) -> float:
    """Check a number against bounds; ``fail(what)`` builds the error to raise."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise fail("must be a number")
    value = float(value)
    if math.isnan(value):
        raise fail("must be a number, not nan")
    if gt is not None and not value > gt:
        raise fail(f"must be > {gt:g}")
    if ge is not None and not value >= ge:
        raise fail(f"must be >= {ge:g}")
    if lt is not None and not value < lt:
        raise fail(f"must be < {lt:g}")
    if le is not None and not value <= le:
        raise fail(f"must be <= {le:g}")
    if math.isinf(value):
        raise fail("must be finite")
    return value
