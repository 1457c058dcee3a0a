"""Ctrl-C that always stops a run: recorded when it arrives, re-raised where it was swallowed.

CasADi catches SIGINT inside a Function call (it prints ``KeyboardInterrupt`` and
may return normally). While :class:`Interrupts` is active, every SIGINT is
recorded and raises :class:`KeyboardInterrupt`; :meth:`Interrupts.check`, called
once per control step, raises again if a solver swallowed it, so a run stops
within one step wherever the signal lands.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType


class Interrupts:
    """Context manager: SIGINT raises and is remembered until the block ends."""

    def __init__(self) -> None:
        self.pending = False
        self._previous = None

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        self.pending = True
        raise KeyboardInterrupt

    def check(self) -> None:
        """Raise :class:`KeyboardInterrupt` if a SIGINT arrived (and was swallowed)."""
        if self.pending:
            raise KeyboardInterrupt

    def __enter__(self) -> Interrupts:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
        if self.pending and exc[0] is None:
            raise KeyboardInterrupt
