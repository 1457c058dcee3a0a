"""A campaign spec: scenarios, seeds, modes and the settings to sweep (TOML file or code).

A spec file (every key but ``scenarios`` optional)::

    name = "granite_gamma"
    description = "Gamma sweep on the short granite run"
    scenarios = ["granite_short"]     # shipped names, or paths relative to this file
    seeds = 10                        # 0..9; or [0, 4, 7]; or { first = 100, count = 10 }
    modes = ["info", "nominal"]       # info-aware runs and/or the gamma = 0 baseline
    set = ["run.time_limit_s=40"]     # overrides of every run, as --set
    compare_to = "nominal"            # or { "local_planner.gamma.gamma0" = 0 }, or "none"

    [grid]                            # every combination of these values
    local_planner.gamma.gamma0 = [0, 5, 15, 50]
    simulator.sensors.velocity_noise_std_mps = [0.001, 0.005]

    [[cells]]                         # and/or explicit points (each crossed with the grid)
    controller.rate_hz = 5.0

A grid or cell key is the dotted key of a scenario setting, a value is what the
scenario file would hold there (so a list-valued setting takes a list of lists
in the grid). Every error names the file, the key and what is allowed; whether
a value suits its setting is checked by the scenario loader itself, once per
scenario and cell, before any run starts (:func:`rattle6d.campaign.plan.plan_campaign`).
"""

from __future__ import annotations

import enum
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rattle6d.exceptions import CampaignError, ScenarioError
from rattle6d.resources import campaign_path
from rattle6d.scenario._table import Table
from rattle6d.scenario.overrides import parse_override

#: Largest seed (NumPy and OMPL seeds are 32-bit).
MAX_SEED = 2**31 - 1
#: Most runs one campaign may plan.
MAX_RUNS = 1_000_000

Setting = tuple[str, Any]


class Mode(enum.Enum):
    """The two kinds of run: information-aware, or the gamma = 0 baseline."""

    INFO = "info"
    NOMINAL = "nominal"

    @property
    def nominal(self) -> bool:
        """Whether runs of this mode are the baseline (``rattle6d.run(nominal=True)``)."""
        return self is Mode.NOMINAL


@dataclass(frozen=True)
class CampaignSpec:
    """What a campaign runs: every scenario x cell x seed x mode.

    Attributes:
        name: Campaign name.
        scenarios: Scenario references (shipped names or file paths).
        seeds: Run seeds.
        modes: Modes run for every scenario, cell and seed.
        overrides: ``section.key=value`` overrides of every run (applied first).
        grid: ``(dotted key, values)`` axes; every combination is a cell.
        cells: Explicit cells, each ``((dotted key, value), ...)``, crossed with the grid.
        compare_to: What each cell's runs are compared with: :attr:`Mode.NOMINAL` (the
            same cell's baseline runs), ``((key, value), ...)`` (the cell with those
            values, same mode), or ``None`` (no comparison).
        description: Free text.
        source: File it was read from (``None`` if built in code).
        save_runs: Each run also writes its folder (``summary.json``, ``log.npz``).
    """

    name: str
    scenarios: tuple[str, ...]
    seeds: tuple[int, ...]
    modes: tuple[Mode, ...] = (Mode.INFO, Mode.NOMINAL)
    overrides: tuple[str, ...] = ()
    grid: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    cells: tuple[tuple[Setting, ...], ...] = ()
    compare_to: Mode | tuple[Setting, ...] | None = Mode.NOMINAL
    description: str = ""
    source: Path | None = None
    save_runs: bool = False

    def __post_init__(self) -> None:
        where = f"{self.source}: " if self.source else "campaign: "
        if not self.name:
            raise CampaignError(f"{where}name must be a non-empty string")
        if not self.scenarios:
            raise CampaignError(f"{where}scenarios must name at least one scenario")
        if not self.seeds or not all(
            isinstance(s, int) and not isinstance(s, bool) and 0 <= s <= MAX_SEED
            for s in self.seeds
        ):
            raise CampaignError(
                f"{where}seeds must be integers in [0, {MAX_SEED}] (at least one), "
                f"got {list(self.seeds)[:5]}"
            )
        for label, items in (("seeds", self.seeds), ("modes", self.modes)):
            if len(set(items)) != len(items):
                raise CampaignError(f"{where}{label} must not repeat, got {list(items)}")
        if not self.modes or not all(isinstance(m, Mode) for m in self.modes):
            raise CampaignError(f"{where}modes must be among info, nominal (at least one)")
        for key, values in self.grid:
            if not values:
                raise CampaignError(f"{where}grid.{key} must list at least one value")
        keys = [key for key, _ in self.grid]
        if len(set(keys)) != len(keys):
            raise CampaignError(f"{where}grid keys must not repeat, got {keys}")
        if self.run_count > MAX_RUNS:
            raise CampaignError(f"{where}plans {self.run_count} runs (at most {MAX_RUNS})")

    @property
    def run_count(self) -> int:
        """Runs the spec plans."""
        n = len(self.scenarios) * len(self.seeds) * len(self.modes) * max(len(self.cells), 1)
        for _, values in self.grid:
            n *= len(values)
        return n


def load_campaign(name_or_path: Path | str) -> CampaignSpec:
    """Read a campaign spec file (or a shipped campaign by name).

    Raises:
        CampaignError: The file is missing, not TOML, or a key is invalid (the
            message names the file, the key and what is allowed).
    """
    path = campaign_path(name_or_path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise CampaignError(f"{path}: cannot read campaign file ({err})") from None
    except tomllib.TOMLDecodeError as err:
        raise CampaignError(f"{path}: not valid TOML ({err})") from None
    try:
        return parse_campaign(data, path)
    except ScenarioError as err:  # the table reader's errors
        raise CampaignError(str(err)) from None


def parse_campaign(data: dict[str, Any], source: Path) -> CampaignSpec:
    """Validate a parsed campaign document (relative scenario paths: against its folder)."""
    top = Table(data, source)
    name = top.string("name", source.stem)
    description = top.string("description", "")
    raw = top.raw("scenarios")
    if isinstance(raw, str):
        raw = [raw]
    if not isinstance(raw, list) or not raw or not all(isinstance(s, str) and s for s in raw):
        raise top.error("scenarios", "must be a non-empty list of scenario names or paths", raw)
    scenarios = []
    for i, ref in enumerate(raw):
        try:
            scenarios.append(resolve_scenario(ref, Path(source).parent))
        except ScenarioError as err:
            raise top.error(f"scenarios[{i}]", f"names no scenario ({err})") from None
    seeds = _seeds(top)
    modes = _modes(top)
    overrides = _overrides(top)
    grid = tuple(_grid(top))
    cells = tuple(_cells(top))
    compare_to = _compare_to(top)
    save_runs = top.boolean("save_runs", False)
    top.finish()
    return CampaignSpec(
        name=name,
        scenarios=tuple(scenarios),
        seeds=seeds,
        modes=modes,
        overrides=overrides,
        grid=grid,
        cells=cells,
        compare_to=compare_to,
        description=description,
        source=Path(source),
        save_runs=save_runs,
    )


def resolve_scenario(ref: str, base: Path | None = None) -> str:
    """What workers load: a shipped scenario's name, or a file's absolute path.

    Args:
        ref: A path (relative to ``base``, else to the working directory) or the
            name of a shipped scenario.
        base: Folder of the campaign file.

    Raises:
        ScenarioError: Neither a file nor a shipped scenario (the shipped names listed).
    """
    from rattle6d.resources import scenario_path, scenarios_dir

    if base is not None and not Path(ref).is_absolute() and (base / ref).is_file():
        return str((base / ref).resolve())
    path = scenario_path(ref)
    if path.parent == scenarios_dir() and not Path(ref).is_file():
        return path.stem  # shipped: found by name on every worker
    return str(path.resolve())


def _seeds(top: Table) -> tuple[int, ...]:
    raw = top.raw("seeds", 1)
    allowed = "an integer count, a list of integers or { first = F, count = N }"
    if isinstance(raw, dict):
        sub = top.table("seeds")
        first = sub.integer("first", 0, ge=0, le=MAX_SEED)
        count = sub.integer("count", ge=1, le=MAX_RUNS)
        sub.finish()
        if first + count - 1 > MAX_SEED:
            raise top.error("seeds", f"must end at or below {MAX_SEED}", raw)
        return tuple(range(first, first + count))
    if isinstance(raw, int) and not isinstance(raw, bool):
        if not 1 <= raw <= MAX_RUNS:
            raise top.error("seeds", f"as a count must be in [1, {MAX_RUNS}]", raw)
        return tuple(range(raw))
    if isinstance(raw, list) and raw:
        for i, s in enumerate(raw):
            if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s <= MAX_SEED:
                raise top.error(f"seeds[{i}]", f"must be an integer in [0, {MAX_SEED}]", s)
        if len(set(raw)) != len(raw):
            raise top.error("seeds", "must not repeat a seed", raw)
        return tuple(raw)
    raise top.error("seeds", f"must be {allowed}", raw)


def _modes(top: Table) -> tuple[Mode, ...]:
    raw = top.raw("modes", ["info", "nominal"])
    names = [m.value for m in Mode]
    if isinstance(raw, str):
        raw = [raw]
    if not isinstance(raw, list) or not raw or not all(m in names for m in raw):
        raise top.error("modes", f"must be a list of {', '.join(names)}", raw)
    if len(set(raw)) != len(raw):
        raise top.error("modes", "must not repeat a mode", raw)
    return tuple(Mode(m) for m in raw)


def _overrides(top: Table) -> tuple[str, ...]:
    raw = top.raw("set", [])
    if not isinstance(raw, list) or not all(isinstance(s, str) for s in raw):
        raise top.error("set", 'must be a list of "section.key=value" strings', raw)
    for i, text in enumerate(raw):
        try:
            parse_override(text)
        except ScenarioError as err:
            raise top.error(f"set[{i}]", f"is not an override: {err}") from None
    return tuple(raw)


def flatten(data: dict[str, Any], prefix: str = "") -> list[Setting]:
    """``{"a": {"b": 1}}`` -> ``[("a.b", 1)]`` (tables descended, other values kept)."""
    out: list[Setting] = []
    for key, value in data.items():
        dotted = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            out += flatten(value, dotted)
        else:
            out.append((dotted, value))
    return out


def _grid(top: Table) -> list[tuple[str, tuple[Any, ...]]]:
    table = top.table("grid")
    axes = []
    for key, values in flatten(table.data):
        if not isinstance(values, list) or not values:
            raise table.error(key, "must be a non-empty list of the values to sweep", values)
        texts = [repr(v) for v in values]
        if len(set(texts)) != len(texts):
            raise table.error(key, "must not repeat a value", values)
        axes.append((key, tuple(values)))
    return axes


def _cells(top: Table) -> list[tuple[Setting, ...]]:
    cells = []
    for cell in top.tables("cells"):
        settings = tuple(flatten(cell.data))
        if not settings:
            raise top.error(cell.prefix, "must set at least one key")
        cells.append(settings)
    return cells


def _compare_to(top: Table) -> Mode | tuple[Setting, ...] | None:
    raw = top.raw("compare_to", "nominal")
    if raw == "nominal":
        return Mode.NOMINAL
    if raw == "none":
        return None
    if isinstance(raw, dict) and raw:
        return tuple(flatten(raw))
    raise top.error(
        "compare_to", 'must be "nominal", "none" or a table of the reference cell\'s values', raw
    )
