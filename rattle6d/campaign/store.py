"""The campaign's results: one Parquet table (``runs.parquet``), one row per run.

The table is rewritten whole and atomically (temporary file, fsync, rename:
:func:`rattle6d.files.write_atomic`) as rows arrive, at most every
``flush_interval_s`` and always when the campaign ends or is interrupted, so
the file on disk is always a complete table of finished runs. A resumed
campaign reads it back and skips the runs it holds.

Columns are the union of the rows' keys (a failed run has no summary columns,
an ISS run other parameter names); each column's type is inferred over all
rows (numbers that are sometimes missing are float64 with nulls).
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from rattle6d.exceptions import CampaignError

#: The table's file name inside a campaign folder.
RUNS_FILE = "runs.parquet"


def runs_table(rows: Sequence[dict[str, Any]]):
    """A ``pyarrow.Table`` of rows (columns in order of first appearance)."""
    import pyarrow as pa

    names: dict[str, None] = {}
    for row in rows:
        names.update(dict.fromkeys(row))
    columns = {}
    for name in names:
        values = [row.get(name) for row in rows]
        try:
            columns[name] = pa.array(values)
        except (pa.ArrowInvalid, pa.ArrowTypeError):  # mixed kinds: keep them as JSON text
            columns[name] = pa.array([None if v is None else json.dumps(v) for v in values])
    return pa.table(columns) if columns else pa.table({"run_id": pa.array([], pa.string())})


def write_runs(path: Path | str, rows: Sequence[dict[str, Any]]) -> Path:
    """Write rows as a Parquet file, atomically."""
    import pyarrow.parquet as pq

    from rattle6d.files import write_atomic

    table = runs_table(rows)
    return write_atomic(path, lambda f: pq.write_table(table, f, compression="zstd"))


def read_runs(path: Path | str) -> list[dict[str, Any]]:
    """The rows of a Parquet file written by :func:`write_runs`.

    Raises:
        CampaignError: The file cannot be read as a table of runs.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    if not Path(path).is_file():
        raise CampaignError(f"{path}: no such table of runs (no run has been recorded there)")
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as err:
        raise CampaignError(
            f"{path}: not a readable table of runs ({err}); move it away or start afresh"
        ) from None
    if "run_id" not in table.column_names:
        raise CampaignError(f"{path}: has no run_id column; not a table of campaign runs")
    return table.to_pylist()


class RunStore:
    """The rows of one campaign folder, kept in memory and flushed to ``runs.parquet``.

    Args:
        folder: The campaign folder.
        order: Run ids in the campaign's order (rows are written in it; others after).
        flush_interval_s: Least time between two writes while rows arrive [s].
    """

    def __init__(
        self, folder: Path | str, order: Iterable[str] = (), flush_interval_s: float = 1.0
    ) -> None:
        self.path = Path(folder) / RUNS_FILE
        self.flush_interval_s = flush_interval_s
        self._order = {rid: i for i, rid in enumerate(order)}
        self._rows: dict[str, dict[str, Any]] = {}
        self._dirty = False
        self._last_flush = -float("inf")

    def load(self) -> int:
        """Read the rows already on disk; returns how many."""
        if self.path.exists():
            for row in read_runs(self.path):
                self._rows[str(row["run_id"])] = row
        return len(self._rows)

    def get(self, run_id: str) -> dict[str, Any] | None:
        """The row of a run, if recorded."""
        return self._rows.get(run_id)

    def add(self, row: dict[str, Any]) -> None:
        """Record (or replace) a run's row and write the table if it is time."""
        self._rows[str(row["run_id"])] = row
        self._dirty = True
        self.flush()

    def flush(self, force: bool = False) -> bool:
        """Write the table if rows changed (and the interval passed, unless ``force``)."""
        now = time.monotonic()
        if not self._dirty or (not force and now - self._last_flush < self.flush_interval_s):
            return False
        write_runs(self.path, self.rows())
        self._dirty = False
        self._last_flush = time.monotonic()
        return True

    def rows(self) -> list[dict[str, Any]]:
        """Every row: the campaign's runs in its order, then rows of other runs."""
        last = len(self._order)
        return sorted(self._rows.values(), key=lambda r: self._order.get(r["run_id"], last))

    def __len__(self) -> int:
        return len(self._rows)
