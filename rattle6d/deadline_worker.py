r"""A forked worker that runs one call after another, each under a wall-time budget.

:func:`rattle6d.deadline.run_with_deadline` forks a fresh child per call: ~20 ms
for the fork and as much again for the copy-on-write faults of a solve, which is
most of a warm local plan. A :class:`DeadlineWorker` forks once and keeps the
child: each call sends the function's number and the inputs down a pipe and reads
the framed result back, so a call costs the solve plus ~1 ms. Everything else is
:mod:`rattle6d.deadline`'s contract:

* **Deterministic below the budget.** The child runs the very objects the parent
  held when it forked (functions are known by number; a function the child does
  not know makes the worker fork again with it), so it computes what an in-process
  call would. The functions must not keep state from one call to the next that
  changes their result (an ``nlpsol`` does not: a call after others gives the bits
  of a first call, checked in the tests).
* **Abandoned at the budget.** A call past its budget kills the child (SIGKILL);
  the next call forks a new one. A child that dies is reported as a failed call.
* **Ctrl-C is not swallowed; no orphans.** The child ignores SIGINT and dies with
  its parent (``PR_SET_PDEATHSIG``); a Ctrl-C while waiting kills it at once.
  :meth:`DeadlineWorker.close` (also run when the worker is garbage-collected)
  ends it.

The same rules as for the per-call fork apply: call from one thread, with one
OpenBLAS thread.
"""

from __future__ import annotations

import gc
import os
import pickle
import signal
import time
import weakref
from collections.abc import Callable
from typing import Any

from rattle6d import deadline as dl

_HEADER = dl._HEADER


class DeadlineWorker:
    """One persistent child process running calls under deadlines, in order."""

    def __init__(self) -> None:
        self._functions: dict[int, Callable[..., Any]] = {}  # number -> function (kept alive)
        self._numbers: dict[int, int] = {}  # id(function) -> number
        self._collectors: dict[int, _Collector] = {}  # id(CasADi Function) -> its caller
        self._known: set[int] = set()  # numbers the current child holds
        self._child = _Child(None, -1, -1)
        self._finalizer = weakref.finalize(self, _Child.stop, self._child)

    def call(self, fn: Callable[..., Any], budget_s: float, /, **kwargs: Any) -> dl.DeadlineOutcome:
        """Run ``fn(**kwargs)`` in the worker; give up after ``budget_s`` seconds.

        Returns:
            The outcome, as :func:`rattle6d.deadline.run_with_deadline` gives it.
        """
        budget = dl._check_budget(budget_s)
        t0 = time.perf_counter()
        number = self._number(fn)
        if number not in self._known or not self._child.alive:
            self._restart()
        child = self._child
        try:
            _write_frame(child.request_fd, pickle.dumps((number, kwargs), -1))
        except OSError as err:  # the child died between two calls
            self._stop()
            return _failed(t0, budget, f"the worker is gone ({err})")
        handed_over = False
        try:
            payload, state = dl._read_result(child.result_fd, time.monotonic() + budget)
            handed_over = True
        finally:
            if not handed_over:  # KeyboardInterrupt while waiting
                self._stop()
        if state == dl._COMPLETE:
            return dl._decode(payload, t0, budget)
        self._stop()
        if state == dl._TIMEOUT:
            message = f"no result within {budget:.3g} s"
            return dl.DeadlineOutcome(
                dl.DeadlineStatus.TIMED_OUT, None, time.perf_counter() - t0, budget, message
            )
        return _failed(t0, budget, "the worker died without a result")

    def call_function(
        self, function: Any, budget_s: float, /, **inputs: Any
    ) -> dl.DeadlineOutcome[dl.FunctionCall]:
        """A CasADi Function by keyword, as :func:`rattle6d.deadline.call_function`."""
        return self.call(self._collector(function), budget_s, inputs=inputs)

    def register(self, fn: Callable[..., Any]) -> None:
        """Make ``fn`` known to the next child (calling it then forks no new one)."""
        self._number(fn)

    def register_function(self, function: Any) -> None:
        """:meth:`register` for a CasADi Function called by :meth:`call_function`."""
        self._number(self._collector(function))

    def start(self) -> None:
        """Fork the child now (with every function registered so far), not at the first call."""
        if not self._child.alive or set(self._functions) != self._known:
            self._restart()

    @property
    def pid(self) -> int | None:
        """Process id of the current child (``None`` when there is none)."""
        return self._child.pid

    def close(self) -> None:
        """End the child (a later call forks a new one)."""
        self._stop()

    # ---- internals ------------------------------------------------------------------------
    def _collector(self, function: Any) -> _Collector:
        collector = self._collectors.get(id(function))
        if collector is None or collector.function is not function:
            collector = self._collectors[id(function)] = _Collector(function)
        return collector

    def _number(self, fn: Callable[..., Any]) -> int:
        key = id(fn)
        if key not in self._numbers or self._functions[self._numbers[key]] is not fn:
            self._numbers[key] = len(self._functions)
            self._functions[self._numbers[key]] = fn
        return self._numbers[key]

    def _stop(self) -> None:
        self._child.stop()
        self._known = set()

    def _restart(self) -> None:
        self._stop()
        request_r, request_w = os.pipe()
        result_r, result_w = os.pipe()
        parent = os.getpid()
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            pid = os.fork()
        except OSError:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
            for fd in (request_r, request_w, result_r, result_w):
                os.close(fd)
            raise
        if pid == 0:
            os.close(request_w)
            os.close(result_r)
            _serve(request_r, result_w, parent, self._functions)
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        os.close(request_r)
        os.close(result_w)
        self._child.replace(pid, request_w, result_r)
        self._known = set(self._functions)


class _Child:
    """The worker's child process and its two pipe ends (mutable, shared with the finalizer)."""

    def __init__(self, pid: int | None, request_fd: int, result_fd: int) -> None:
        self.replace(pid, request_fd, result_fd)

    def replace(self, pid: int | None, request_fd: int, result_fd: int) -> None:
        self.pid, self.request_fd, self.result_fd = pid, request_fd, result_fd

    @property
    def alive(self) -> bool:
        return self.pid is not None

    def stop(self) -> None:
        if self.pid is None:
            return
        for fd in (self.request_fd, self.result_fd):
            try:
                os.close(fd)
            except OSError:
                pass
        dl._REAPER.kill(self.pid)
        self.replace(None, -1, -1)


class _Collector:
    """Calls one CasADi Function and collects its outputs and ``stats()``."""

    def __init__(self, function: Any) -> None:
        self.function = function

    def __call__(self, inputs: dict[str, Any]) -> dl.FunctionCall:
        return dl._call_and_collect(self.function, inputs)


def _write_frame(fd: int, payload: bytes) -> None:
    view = memoryview(_HEADER.pack(len(payload)) + payload)
    while view:
        view = view[os.write(fd, view) :]


def _read_frame(fd: int) -> bytes | None:
    """One framed message (blocking); ``None`` at end of file."""
    buffer = bytearray()
    expected = None
    while expected is None or len(buffer) < expected:
        data = os.read(fd, 1 << 20)
        if not data:
            return None
        buffer += data
        if expected is None and len(buffer) >= _HEADER.size:
            expected = _HEADER.size + _HEADER.unpack_from(buffer)[0]
    return bytes(buffer[_HEADER.size :])


def _failed(t0: float, budget: float, message: str) -> dl.DeadlineOutcome:
    elapsed = time.perf_counter() - t0
    return dl.DeadlineOutcome(dl.DeadlineStatus.FAILED, None, elapsed, budget, message)


def _serve(request_fd: int, result_fd: int, parent: int, functions: dict) -> None:
    """The child: answer requests until the parent closes the pipe (never returns)."""
    code = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
        gc.disable()  # no finalizer of the parent's objects runs here
        if dl._LIBC is not None:
            dl._LIBC.prctl(dl._PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent:  # the parent died before prctl
            os._exit(1)
        while True:
            request = _read_frame(request_fd)
            if request is None:  # the parent closed the pipe: done
                code = 0
                break
            number, kwargs = pickle.loads(request)
            fn = functions[number]
            try:
                payload = pickle.dumps((True, fn(**kwargs)), pickle.HIGHEST_PROTOCOL)
            except BaseException as err:  # reported to the parent, never raised here
                payload = pickle.dumps((False, f"{type(err).__name__}: {err}"))
            _write_frame(result_fd, payload)
    finally:
        os._exit(code)
