"""Progress of a campaign on the terminal: runs done / failed and the ETA.

A tqdm bar on a terminal; when the output is piped, one plain line at every
tenth of the runs instead.
"""

from __future__ import annotations

import sys
from typing import Any, TextIO

from tqdm import tqdm


def _duration(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    seconds = round(seconds)
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}h{m:02d}m" if h else f"{m}m{s:02d}s" if m else f"{s}s"


class CampaignProgress:
    """``progress`` / ``on_start`` callbacks of :func:`rattle6d.campaign.run_campaign`.

    Args:
        name: The campaign's name.
        where: Where it runs (for the first line).
        stream: Where to write (standard error by default).
        quiet: Write nothing.
    """

    def __init__(
        self, name: str, where: str, stream: TextIO | None = None, quiet: bool = False
    ) -> None:
        self.name, self.where, self.quiet = name, where, quiet
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._bar: tqdm | None = None
        self._next_line = 0

    def start(self, counts, client: Any) -> None:
        """Before the first run: what is skipped, how many runs on how many workers."""
        if self.quiet:
            return
        n = len(client.scheduler_info(n_workers=-1)["workers"])
        if counts.skipped:
            self._write(f"{counts.skipped} of {counts.total} runs already recorded: skipped")
        self._write(f"{self.name}: {counts.pending} runs on {n} Dask workers ({self.where})")
        if self.tty:
            self._bar = tqdm(
                total=counts.pending, unit="run", desc=self.name, file=self.stream, smoothing=0.1
            )

    def __call__(self, row: dict[str, Any], counts) -> None:
        """One run finished."""
        if self.quiet:
            return
        if row.get("error"):
            line = f"run {row['run_id']} ({row['mode']}, seed {row['seed']}) {row['status']}"
            self._write(f"{line}: {row['error'][:200]}")
        if self._bar is not None:
            self._bar.set_postfix_str(f"failed {counts.failed}", refresh=False)
            self._bar.update()
        elif counts.done >= self._next_line or counts.done == counts.pending:
            self._next_line = counts.done + max(1, counts.pending // 10)
            self._write(
                f"{self.name}: {counts.done}/{counts.pending} runs ({counts.failed} failed), "
                f"ETA {_duration(counts.eta_s())}"
            )

    def close(self) -> None:
        """End the bar."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def _write(self, text: str) -> None:
        if self._bar is not None:
            self._bar.write(text, file=self.stream)
        else:
            self.stream.write(text + "\n")
            self.stream.flush()
