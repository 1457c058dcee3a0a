"""A campaign's runs: cells of the grid, one task per scenario x cell x seed x mode, run ids.

A run's id is a digest of what it computes: the scenario file's bytes, the
overrides (the campaign's, then the cell's), the mode and the seed. The same run
in another campaign, or after the spec grew, has the same id, so a resumed
campaign skips it; an edited scenario file gives new ids.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from rattle6d.campaign.spec import CampaignSpec, Mode, Setting
from rattle6d.exceptions import CampaignError, ScenarioError

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def toml_value(value: Any) -> str:
    """A value as TOML text (the right-hand side of an override)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        items = (
            f"{k if _BARE_KEY.match(k) else json.dumps(k)} = {toml_value(v)}"
            for k, v in value.items()
        )
        return "{ " + ", ".join(items) + " }"
    raise CampaignError(f"cannot write {value!r} as a TOML value (numbers, strings, lists, tables)")


@dataclass(frozen=True)
class Cell:
    """One point of the campaign's grid.

    Attributes:
        index: Position in the campaign's cells.
        settings: ``(dotted key, value)`` pairs, in the spec's order.
    """

    index: int
    settings: tuple[Setting, ...]

    @property
    def overrides(self) -> tuple[str, ...]:
        """The cell as ``section.key=value`` overrides."""
        return tuple(f"{k}={toml_value(v)}" for k, v in self.settings)

    @property
    def label(self) -> str:
        """``key=value, ...`` (``scenario as is`` for the empty cell)."""
        return ", ".join(self.overrides) or "scenario as is"

    def value(self, key: str) -> Any:
        """The cell's value of ``key`` (``None`` if it sets none)."""
        return dict(self.settings).get(key)


@dataclass(frozen=True)
class RunTask:
    """One run, as handed to a worker (plain data: it pickles).

    Attributes:
        run_id: Digest of what the run computes.
        scenario: What the worker loads (a shipped name or an absolute path).
        scenario_sha256: Digest of the scenario file's bytes (checked by the worker).
        overrides: The campaign's overrides, then the cell's.
        cell: Index of the cell.
        mode: Info-aware or nominal.
        seed: Run seed.
        log_dir: Folder the run writes (``summary.json``, ``log.npz``), if any.
    """

    run_id: str
    scenario: str
    scenario_sha256: str
    overrides: tuple[str, ...]
    cell: int
    mode: Mode
    seed: int
    log_dir: str | None = None


@dataclass(frozen=True)
class CampaignPlan:
    """A spec expanded into its cells and runs.

    Attributes:
        spec: The spec.
        cells: Its cells (one empty cell when there is no grid).
        scenario_names: Scenario reference -> the scenario's name.
        tasks: Every run, grouped by scenario and cell (a worker reuses its solvers).
    """

    spec: CampaignSpec
    cells: tuple[Cell, ...]
    scenario_names: dict[str, str]
    tasks: tuple[RunTask, ...]

    def reference_cell(self, cell: Cell) -> Cell | None:
        """The cell ``cell`` is compared with when ``compare_to`` names values."""
        target = self.spec.compare_to
        if not isinstance(target, tuple):
            return None
        wanted = dict(cell.settings) | dict(target)
        for other in self.cells:
            if dict(other.settings) == wanted:
                return other
        return None


def expand_cells(spec: CampaignSpec) -> tuple[Cell, ...]:
    """Every explicit cell crossed with every combination of the grid (spec order)."""
    explicit = spec.cells or ((),)
    axes = [[(key, v) for v in values] for key, values in spec.grid]
    cells = []
    for base in explicit:
        for point in itertools.product(*axes):
            settings = dict(base)
            settings.update(point)
            cells.append(Cell(len(cells), tuple(settings.items())))
    return tuple(cells)


def run_id(scenario_sha256: str, overrides: tuple[str, ...], mode: Mode, seed: int) -> str:
    """Digest of one run's inputs (16 hex digits)."""
    text = json.dumps([scenario_sha256, list(overrides), mode.value, seed])
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def file_sha256(path: Path | str) -> str:
    """Digest of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def plan_campaign(
    spec: CampaignSpec,
    *,
    check: bool = True,
    log_root: Path | str | None = None,
    log_name: Callable[[RunTask], str] | None = None,
) -> CampaignPlan:
    """Expand a spec into its runs, checking each scenario x cell before anything runs.

    Args:
        spec: The spec.
        check: Load every scenario with every cell's overrides (the loader's own
            checks: the file, the key and what is allowed).
        log_root: Folder of the runs' own folders (with ``spec.save_runs`` or a
            ``log_name``).
        log_name: Name of a run's folder (default: its id).

    Raises:
        CampaignError: A scenario, an override or a cell is invalid, or two runs repeat.
    """
    from rattle6d.resources import scenario_path
    from rattle6d.scenario import load_scenario

    where = f"{spec.source}" if spec.source else "campaign"
    cells = expand_cells(spec)
    names: dict[str, str] = {}
    digests: dict[str, str] = {}
    for ref in spec.scenarios:
        try:
            digests[ref] = file_sha256(scenario_path(ref))
        except (ScenarioError, OSError) as err:
            raise CampaignError(f"{where}: scenarios: {err}") from None
    tasks, seen = [], {}
    for ref in spec.scenarios:
        for cell in cells:
            overrides = (*spec.overrides, *cell.overrides)
            if check or ref not in names:
                try:
                    names[ref] = load_scenario(ref, overrides).name
                except ScenarioError as err:
                    raise CampaignError(f"{where}: cell [{cell.label}]: {err}") from None
            for seed in spec.seeds:
                for mode in spec.modes:
                    rid = run_id(digests[ref], overrides, mode, seed)
                    if rid in seen:
                        raise CampaignError(
                            f"{where}: scenario {ref}, cell [{cell.label}], seed {seed}, "
                            f"{mode.value} repeats the run of {seen[rid]} "
                            "(give distinct scenarios and cells)"
                        )
                    seen[rid] = f"scenario {ref}, cell [{cell.label}]"
                    tasks.append(RunTask(rid, ref, digests[ref], overrides, cell.index, mode, seed))
    if isinstance(spec.compare_to, tuple):
        keys = {k for c in cells for k, _ in c.settings}
        unknown = [k for k, _ in spec.compare_to if k not in keys]
        if unknown or not any(
            dict(c.settings) == dict(c.settings) | dict(spec.compare_to) for c in cells
        ):
            raise CampaignError(
                f"{where}: compare_to must name values of a grid or cell key "
                f"(keys: {', '.join(sorted(keys)) or 'none'}), got "
                f"{', '.join(f'{k}={toml_value(v)}' for k, v in spec.compare_to)}"
            )
    if log_root is not None and (spec.save_runs or log_name is not None):
        name = log_name or (lambda t: t.run_id)
        tasks = [replace(t, log_dir=str(Path(log_root) / name(t))) for t in tasks]
    return CampaignPlan(spec, cells, names, tuple(tasks))
