r"""Run one solver call under a wall-time budget, in a child process that can be abandoned.

Nothing inside fatrop bounds a solve in time. Its one limit, ``max_iter``, counts
iterations (restoration ones included), but a NaN in the KKT matrix makes the
inertia correction of a single iteration refactorise forever: blasfeo's Cholesky
turns a NaN pivot into 0, which is "indefinite" at any regularisation. There is no
time option (``max_wall_time``, ``max_cpu_time`` are rejected), the fatrop plugin
never calls CasADi's ``iteration_callback``, and Ctrl-C does not reach it. So the
call runs in a forked child: it inherits the built solver copy-on-write, runs the
call, pickles the result into a pipe and exits; the parent waits at most
``budget_s``, else SIGKILLs the child.

* **Deterministic below the budget.** The child is a copy of the caller at the
  moment of the call and computes the same bits an in-process call would. (Python's
  ``random`` module is reseeded in a forked child: ``fn`` must not use its global
  generator.) Whatever the call changes in the caller's objects, e.g. a CasADi
  Function's ``stats()``, changes in the child only: return it (:func:`call_function`
  returns the stats with the outputs).
* **Ctrl-C is not swallowed.** The child ignores SIGINT; the parent, waiting in
  ``poll``, gets the ``KeyboardInterrupt`` at once and kills the child. In process
  (``budget_s=None``), a SIGINT a solver caught is re-raised after the call.
* **No zombies, no orphans.** Children are reaped by a daemon thread as soon as
  they exit (their address-space teardown stays off the caller's path); a child
  whose parent dies is killed by the kernel (``PR_SET_PDEATHSIG``).
* **Cost.** Fork plus copy-on-write: ~15 ms a call in a 0.3 GB process (3-DOF
  planner), ~20-45 ms in a 0.9 GB one (6-DOF) (``tools/bench_deadline.py``).

Fork only from one solving thread per process, and with one OpenBLAS thread
(``OPENBLAS_NUM_THREADS=1``): a lock another thread holds at the fork stays held in
the child (the call then times out), and OpenBLAS's own fork handler deadlocks the
caller when another thread is inside a multithreaded BLAS call.
"""

from __future__ import annotations

import ctypes
import enum
import gc
import math
import os
import pickle
import select
import signal
import struct
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np

from rattle6d.exceptions import DeadlineError

T = TypeVar("T")

_HEADER = struct.Struct("<Q")  # payload length
_READ_CHUNK = 1 << 20
_PR_SET_PDEATHSIG = 1


class DeadlineStatus(enum.Enum):
    """How a call under a deadline ended."""

    COMPLETED = "completed"  #: The call returned; ``value`` is its result.
    TIMED_OUT = "timed_out"  #: The budget ran out; the child was killed.
    FAILED = "failed"  #: The call raised, or the child died; ``message`` says how.


@dataclass(frozen=True)
class DeadlineOutcome(Generic[T]):
    """Result of :func:`run_with_deadline`.

    Attributes:
        status: How the call ended.
        value: The call's return value (``None`` unless completed).
        elapsed_s: Wall time of the whole call, fork and result transfer included [s].
        budget_s: The budget it ran under [s] (``None``: in process, no deadline).
        message: Why it did not complete (empty when it did).
    """

    status: DeadlineStatus
    value: T | None
    elapsed_s: float
    budget_s: float | None
    message: str = ""

    @property
    def completed(self) -> bool:
        """The call returned within the budget."""
        return self.status is DeadlineStatus.COMPLETED

    @property
    def timed_out(self) -> bool:
        """The budget ran out and the call was abandoned."""
        return self.status is DeadlineStatus.TIMED_OUT


@dataclass(frozen=True)
class FunctionCall:
    """Outputs of one CasADi Function call and the Function's ``stats()`` after it.

    Attributes:
        outputs: Output name -> dense numpy array (same bits as the DM outputs).
        stats: ``function.stats()`` right after the call (an nlpsol's ``success``,
            ``return_status``, ``iter_count``, timings).
    """

    outputs: dict[str, np.ndarray]
    stats: dict[str, Any]


def run_with_deadline(
    fn: Callable[..., T], budget_s: float | None, /, *args: Any, **kwargs: Any
) -> DeadlineOutcome[T]:
    """Run ``fn(*args, **kwargs)`` and give up after ``budget_s`` seconds.

    Args:
        fn: The call; its return value must pickle (numpy arrays, dicts, numbers).
        budget_s: Wall-time budget [s], > 0; ``None`` runs ``fn`` in this process
            with no deadline (an exception it raises then propagates).
        *args: Positional arguments of ``fn``.
        **kwargs: Keyword arguments of ``fn``.

    Returns:
        The outcome: completed with the value, timed out, or failed with a message
        (``fn`` raised in the child, or the child died, e.g. of a segfault).

    Raises:
        DeadlineError: ``budget_s`` is not a positive finite number, or this
            platform has no ``os.fork``.
        KeyboardInterrupt: Ctrl-C during the call (the child is killed first).
    """
    if budget_s is None:
        t0 = time.perf_counter()
        with interrupt_guard():
            value = fn(*args, **kwargs)
        return DeadlineOutcome(DeadlineStatus.COMPLETED, value, time.perf_counter() - t0, None)
    budget = _check_budget(budget_s)
    t0 = time.perf_counter()
    deadline = time.monotonic() + budget
    read_fd, write_fd = os.pipe()
    parent_pid = os.getpid()
    # SIGINT blocked until the child is in the parent's hands (try/finally below)
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        pid = os.fork()
    except OSError as err:  # e.g. ENOMEM: a failed call, not a crashed loop
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        os.close(read_fd)
        os.close(write_fd)
        elapsed = time.perf_counter() - t0
        return DeadlineOutcome(DeadlineStatus.FAILED, None, elapsed, budget, f"fork: {err}")
    if pid == 0:  # child: never returns into the caller's stack
        _child(read_fd, write_fd, parent_pid, fn, args, kwargs)
    handed_over = False
    try:
        os.close(write_fd)
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        payload, state = _read_result(read_fd, deadline)
        if state == _COMPLETE:
            _REAPER.add(pid)  # its exit (address-space teardown) is off the caller's path
            handed_over = True
            return _decode(payload, t0, budget)
        if state == _TIMEOUT:
            _REAPER.kill(pid)
            status, message = DeadlineStatus.TIMED_OUT, f"no result within {budget:.3g} s"
        else:  # it closed the pipe without a whole result
            status, message = DeadlineStatus.FAILED, _death(_waitpid(pid))
        handed_over = True
        return DeadlineOutcome(status, None, time.perf_counter() - t0, budget, message)
    finally:
        os.close(read_fd)
        if not handed_over:  # an exception (KeyboardInterrupt) while waiting
            _REAPER.kill(pid)


def call_function(
    function: Any, budget_s: float | None, /, **inputs: Any
) -> DeadlineOutcome[FunctionCall]:
    """Call a CasADi Function (e.g. an ``nlpsol``) by keyword under a deadline.

    Args:
        function: The built ``casadi.Function``.
        budget_s: Wall-time budget [s]; ``None``: in process, no deadline.
        **inputs: The Function's inputs by name (``x0=..., p=..., lbx=...``).

    Returns:
        The outcome; when completed, a :class:`FunctionCall` with the outputs and
        the Function's ``stats()``.
    """
    return run_with_deadline(_call_and_collect, budget_s, function, inputs)


def _call_and_collect(function: Any, inputs: dict[str, Any]) -> FunctionCall:
    out = function(**inputs)
    outputs = {k: np.array(v, dtype=float, order="F") for k, v in out.items()}
    return FunctionCall(outputs, dict(function.stats()))


@contextmanager
def interrupt_guard() -> Iterator[None]:
    """Re-raise a Ctrl-C that a solver caught during the ``with`` block.

    CasADi turns a SIGINT during a Function call into a printed
    ``KeyboardInterrupt`` and may still return (even ``success``). Inside this
    guard (main thread, default SIGINT handler only; elsewhere it does nothing) a
    SIGINT is recorded, and ``KeyboardInterrupt`` is raised when the block ends.
    """
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield
        return
    caught: list[int] = []

    def handler(signum: int, frame: Any) -> None:
        caught.append(signum)
        raise KeyboardInterrupt  # stops whatever checks for it (CasADi does)

    signal.signal(signal.SIGINT, handler)
    try:
        yield
    except BaseException as err:  # e.g. the solver's own error after the interrupt
        if caught and not isinstance(err, KeyboardInterrupt):
            raise KeyboardInterrupt from err
        raise
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if caught:
        raise KeyboardInterrupt


def _check_budget(budget_s: float) -> float:
    try:
        budget = float(budget_s)
    except (TypeError, ValueError):
        budget = math.nan
    if not (math.isfinite(budget) and budget > 0):
        raise DeadlineError(f"budget_s must be finite and > 0 [s], or None; got {budget_s!r}")
    if not hasattr(os, "fork"):
        raise DeadlineError(
            f"deadlines need os.fork, which {sys.platform} lacks; use budget_s=None"
        )
    return budget


def _child(read_fd: int, write_fd: int, parent_pid: int, fn, args, kwargs) -> None:
    code = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
        gc.disable()  # no finalizer of the parent's objects runs here
        if _LIBC is not None:
            _LIBC.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        if os.getppid() != parent_pid:  # the parent died before prctl
            os._exit(1)
        os.close(read_fd)
        try:
            payload = pickle.dumps((True, fn(*args, **kwargs)), pickle.HIGHEST_PROTOCOL)
        except BaseException as err:  # reported to the parent, never raised here
            payload = pickle.dumps((False, f"{type(err).__name__}: {err}"))
        view = memoryview(_HEADER.pack(len(payload)) + payload)
        while view:
            view = view[os.write(write_fd, view) :]
        code = 0
    finally:
        os._exit(code)


_COMPLETE, _TIMEOUT, _BROKEN = "complete", "timeout", "broken"


def _read_result(fd: int, deadline: float) -> tuple[bytes, str]:
    """The child's framed result, read until complete, the deadline, or end of file."""
    poller = select.poll()
    poller.register(fd, select.POLLIN | select.POLLHUP | select.POLLERR)
    buffer = bytearray()
    expected = None
    while expected is None or len(buffer) < expected:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            return bytes(buffer), _TIMEOUT
        if not poller.poll(max(1, math.ceil(remaining * 1e3))):
            continue
        data = os.read(fd, _READ_CHUNK)
        if not data:
            return bytes(buffer), _BROKEN
        buffer += data
        if expected is None and len(buffer) >= _HEADER.size:
            expected = _HEADER.size + _HEADER.unpack_from(buffer)[0]
    return bytes(buffer[_HEADER.size :]), _COMPLETE


def _decode(payload: bytes, t0: float, budget: float) -> DeadlineOutcome:
    ok, value = pickle.loads(payload)
    elapsed = time.perf_counter() - t0
    if not ok:
        return DeadlineOutcome(DeadlineStatus.FAILED, None, elapsed, budget, value)
    return DeadlineOutcome(DeadlineStatus.COMPLETED, value, elapsed, budget)


def _death(wait_status: int) -> str:
    if os.WIFSIGNALED(wait_status):
        return f"the child died of signal {os.WTERMSIG(wait_status)} without a result"
    code = os.waitstatus_to_exitcode(wait_status)
    return f"the child exited with status {code} without a result"


def _waitpid(pid: int) -> int:
    """Reap the child; its wait status (0 if another library's SIGCHLD handler did)."""
    try:
        return os.waitpid(pid, 0)[1]
    except ChildProcessError:
        return 0


class _Reaper:
    """Reaps finished and killed children on a daemon thread, so no zombie lingers.

    A child's exit tears down its copy of the address space (~50 ms for a 1 GB
    process): waiting for it on the caller's path would double the cost.
    """

    def __init__(self) -> None:
        self._reset()

    def _reset(self) -> None:
        """Fresh state (also in every forked child: the parent's lock may be held)."""
        self._cond = threading.Condition()
        self._pending: list[int] = []
        self._thread: threading.Thread | None = None

    def add(self, pid: int) -> None:
        with self._cond:
            self._pending.append(pid)
            if self._thread is None or not self._thread.is_alive():
                self._thread = threading.Thread(
                    target=self._run, name="rattle6d-deadline-reaper", daemon=True
                )
                self._thread.start()
            self._cond.notify_all()

    def kill(self, pid: int) -> None:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:  # pragma: no cover - already reaped elsewhere
            pass
        self.add(pid)

    def wait(self, timeout_s: float | None) -> bool:
        with self._cond:
            return self._cond.wait_for(lambda: not self._pending, timeout_s)

    def _run(self) -> None:
        while True:
            with self._cond:
                self._cond.wait_for(lambda: bool(self._pending))
                pid = self._pending[0]
            _waitpid(pid)
            with self._cond:
                self._pending.remove(pid)
                self._cond.notify_all()


_REAPER = _Reaper()
os.register_at_fork(after_in_child=_REAPER._reset)


def wait_for_children(timeout_s: float | None = None) -> bool:
    """Block until every child of earlier calls has been reaped (tests, shutdown).

    Args:
        timeout_s: Longest wait [s] (``None``: no limit).

    Returns:
        ``True`` when none is left.
    """
    return _REAPER.wait(timeout_s)


def _load_libc():
    try:
        libc = ctypes.CDLL(None)
        libc.prctl.argtypes = [ctypes.c_int] + [ctypes.c_ulong] * 4
    except (OSError, AttributeError):  # not Linux: no PR_SET_PDEATHSIG
        return None
    return libc


_LIBC = _load_libc()  # resolved here: the child must not load libraries
