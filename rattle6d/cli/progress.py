"""Progress of a run on the terminal: setup, then simulated time against the planned duration.

On a terminal a tqdm bar (percentage, rate, ETA, the current estimate); when the
output is piped, plain lines at every tenth of the planned duration instead of
carriage-return frames.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

from tqdm import tqdm


class RunProgress:
    """Progress callback of :func:`rattle6d.run` (``(time_s, planned_s, phase, estimate)``).

    Args:
        stream: Where to write (standard error by default).
        check: Called at every update (e.g. :meth:`Interrupts.check`).
    """

    def __init__(self, stream: TextIO | None = None, check=None) -> None:
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.check = check
        self._bar: tqdm | None = None
        self._started = False
        self._setup_t0 = time.perf_counter()
        self._next_line = 0.0
        self._planned = 0.0
        self._t = 0.0

    def setup(self, what: str) -> None:
        """Say what the run is doing before its first control step."""
        self._setup_t0 = time.perf_counter()
        self.stream.write(f"setup: {what} ...\n")
        self.stream.flush()

    def __call__(self, t_s: float, planned_s: float, phase: str, estimate) -> None:
        """One control step: simulated time, planned end, phase, current estimate."""
        if self.check is not None:
            self.check()
        self._t, self._planned = t_s, max(planned_s, t_s, 1e-9)
        est = " ".join(f"{k}={v[0]:.4g}" for k, v in estimate.as_dict().items())
        if not self._started:
            self._started = True
            setup_s = time.perf_counter() - self._setup_t0
            self.stream.write(f"setup done in {setup_s:.1f} s; planned motion {planned_s:.1f} s\n")
            if self.tty:
                self._bar = tqdm(
                    total=round(self._planned, 1),
                    unit="s",
                    file=self.stream,
                    bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s sim [{elapsed}<{remaining}] "
                    "{postfix}",
                    mininterval=0.2,
                )
        if self._bar is not None:
            self._bar.total = round(self._planned, 1)
            self._bar.n = round(min(t_s, self._planned), 1)
            self._bar.set_postfix_str(f"{phase} {est}", refresh=False)
            self._bar.refresh()
        elif t_s >= self._next_line:
            pct = 100.0 * min(t_s / self._planned, 1.0)
            self.stream.write(
                f"t = {t_s:6.1f} s of {self._planned:.1f} s ({pct:3.0f} %) {phase} {est}\n"
            )
            self.stream.flush()
            self._next_line = t_s + max(self._planned / 10.0, 1.0)

    def close(self, reached: bool) -> None:
        """End the bar (at 100 % when the goal was reached)."""
        if self._bar is not None:
            if reached:
                self._bar.total = self._bar.n = round(self._t, 1)
            self._bar.refresh()
            self._bar.close()
        elif reached:
            self.stream.write(f"t = {self._t:6.1f} s of {self._t:.1f} s (100 %) goal reached\n")
            self.stream.flush()
