"""One row per run: campaign keys, status, every summary figure, and where it ran.

A row is a flat dict: nested summary entries become dotted columns
(``theta_std.Izz``, ``fallbacks.nmpc``), lists become JSON text, and the whole
summary is kept as ``summary_json`` (exact: floats are written with ``repr``).
The provenance columns (worker, timings) differ from one execution to the next;
every other column is a function of the run's inputs, bit for bit
(:func:`row_fingerprint` compares them).
"""

from __future__ import annotations

import enum
import json
import math
from typing import Any

from rattle6d.campaign.plan import CampaignPlan, RunTask, toml_value


class RunStatus(enum.Enum):
    """How a run ended: the loop's outcome, or why there is none."""

    REACHED = "reached"  #: The goal region was reached.
    TIMEOUT = "timeout"  #: The run's time limit came first.
    COLLISION = "collision"  #: The robot touched an obstacle.
    NO_GLOBAL_PLAN = "no_global_plan"  #: No first global plan was found.
    FAILED = "failed"  #: The run raised (``error`` and ``traceback`` say what).
    CRASHED = "crashed"  #: The run killed its worker process every time it was tried.

    @property
    def failed(self) -> bool:
        """The run produced no summary."""
        return self in (RunStatus.FAILED, RunStatus.CRASHED)


#: Columns that change between executions of the same run (where, when, how fast).
PROVENANCE_COLUMNS = (
    "worker",
    "host",
    "worker_pid",
    "started_unix",
    "task_s",
    "task_cpu_s",
    "solver_cache_hit",
    "blas_threads",
    "rattle6d_version",
    "traceback",
    "scenario_file",
    "wall_time_s",
    "setup_s",
    "loop_s",
    "real_time_factor",
    "real_time_factor_with_setup",
    *(f"{t}.{s}" for t in ("local_plan_ms", "nmpc_ms") for s in ("median", "p95", "max")),
)
#: Summary entries measured in wall time or naming the machine (left out of comparisons).
WALL_SUMMARY_KEYS = (
    "scenario_file",
    "wall_time_s",
    "setup_s",
    "loop_s",
    "real_time_factor",
    "real_time_factor_with_setup",
    "local_plan_ms",
    "nmpc_ms",
)
#: Summary entries the campaign keys already hold.
_KEYS_OF_SUMMARY = ("scenario", "seed", "status", "overrides")


def flatten_summary(summary: dict[str, Any]) -> dict[str, Any]:
    """Summary entries as columns: dicts descended (dotted names), lists as JSON text."""
    from rattle6d.files import jsonable

    out: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, dict):
            for k, v in value.items():
                walk(f"{prefix}.{k}" if prefix else str(k), v)
        elif isinstance(value, list | tuple):
            out[prefix] = json.dumps(jsonable(value), allow_nan=False)
        elif isinstance(value, float) and not math.isfinite(value):
            out[prefix] = None
        else:
            out[prefix] = value

    for key, value in summary.items():
        if key not in _KEYS_OF_SUMMARY:
            walk(key, value)
    return out


def summary_row(task: RunTask, summary: dict[str, Any]) -> dict[str, Any]:
    """The row of a run that returned a summary."""
    from rattle6d.files import jsonable

    return {
        "run_id": task.run_id,
        "status": RunStatus(summary["status"]).value,
        "error": None,
        **flatten_summary(summary),
        "summary_json": json.dumps(jsonable(summary), allow_nan=False),
    }


def failed_row(task: RunTask, status: RunStatus, error: str, traceback: str | None) -> dict:
    """The row of a run that produced no summary."""
    return {
        "run_id": task.run_id,
        "status": status.value,
        "error": error,
        "traceback": traceback,
    }


def campaign_keys(plan: CampaignPlan, task: RunTask) -> dict[str, Any]:
    """The columns saying which run a row is (the grid values as ``set.<key>``)."""
    cell = plan.cells[task.cell]
    keys: dict[str, Any] = {
        "run_id": task.run_id,
        "campaign": plan.spec.name,
        "scenario": plan.scenario_names.get(task.scenario, task.scenario),
        "scenario_ref": task.scenario,
        "scenario_sha256": task.scenario_sha256,
        "cell": task.cell,
        "cell_label": cell.label,
        "mode": task.mode.value,
        "seed": task.seed,
        "overrides": list(task.overrides),
    }
    for key, values in grid_columns(plan).items():
        keys[key] = values(cell.value(key.removeprefix("set.")))
    return keys


def grid_columns(plan: CampaignPlan) -> dict[str, Any]:
    """``set.<key>`` -> how a cell's value is stored (a number, else its TOML text)."""
    out = {}
    keys: list[str] = []
    for cell in plan.cells:
        keys += [k for k, _ in cell.settings if k not in keys]
    for key in keys:
        values = [c.value(key) for c in plan.cells if c.value(key) is not None]
        numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
        out[f"set.{key}"] = _as_number if numeric else _as_text
    return out


def _as_number(v: Any) -> float | None:
    return None if v is None else float(v)


def _as_text(v: Any) -> str | None:
    return None if v is None else toml_value(v)


def summary_of(row: dict[str, Any]) -> dict[str, Any] | None:
    """The run's ``summary.json`` content (``None`` for a failed run)."""
    text = row.get("summary_json")
    return json.loads(text) if text else None


def deterministic_part(summary: dict[str, Any]) -> dict[str, Any]:
    """A summary without its wall-time entries."""
    return {k: v for k, v in summary.items() if k not in WALL_SUMMARY_KEYS}


def row_fingerprint(row: dict[str, Any]) -> dict[str, Any]:
    """Every column that must be equal bit for bit between executions, floats as hex."""
    out = {}
    for key, value in row.items():
        if key in PROVENANCE_COLUMNS:
            continue
        if key == "summary_json" and value:
            value = _exact(deterministic_part(json.loads(value)))
        out[key] = _exact(value)
    return out


def _exact(value: Any) -> Any:
    """Floats as their exact hex text (integers too: a column may hold both)."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value).hex()
    if isinstance(value, dict):
        return {k: _exact(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_exact(v) for v in value]
    return value
