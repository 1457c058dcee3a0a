"""Ctrl-C that always stops a command: recorded when it arrives, re-raised where it was swallowed.

CasADi polls Python's signal handlers inside a Function call and turns a SIGINT
into a printed ``KeyboardInterrupt`` that the call may swallow (it can still
return, even ``success``), in a solve as in building a solver. While
:class:`Interrupts` is active, every SIGINT is recorded and raises
:class:`KeyboardInterrupt`; :meth:`Interrupts.check`, called once per control step
and before anything is written, raises again if a solver swallowed it, so a
command stops within one step wherever the signal lands. One record is shared by
nested blocks, so a signal swallowed before an inner block began is not lost.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType

_state = {"pending": False, "depth": 0}


class Interrupts:
    """Context manager: SIGINT raises and is remembered until the outermost block ends."""

    def __init__(self) -> None:
        self._previous = None

    @property
    def pending(self) -> bool:
        """A SIGINT arrived during the active blocks."""
        return _state["pending"]

    @staticmethod
    def _handler(signum: int, frame: FrameType | None) -> None:
        _state["pending"] = True
        raise KeyboardInterrupt

    def check(self) -> None:
        """Raise :class:`KeyboardInterrupt` if a SIGINT arrived (and was swallowed)."""
        if _state["pending"]:
            raise KeyboardInterrupt

    @staticmethod
    def handled() -> None:
        """Forget the recorded SIGINT: the command ended on it as it should (a server)."""
        _state["pending"] = False

    def __enter__(self) -> Interrupts:
        if threading.current_thread() is threading.main_thread():
            if _state["depth"] == 0:
                _state["pending"] = False
            _state["depth"] += 1
            self._previous = signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        if self._previous is None:
            return
        signal.signal(signal.SIGINT, self._previous)
        _state["depth"] -= 1
        if _state["pending"] and exc[0] is None:
            raise KeyboardInterrupt
