"""A persistent forked worker running solver calls under wall-time budgets."""

from __future__ import annotations

import faulthandler
import gc
import os
import signal
import threading
import time

import numpy as np
import pytest
from deadline_problems import (
    FEASIBLE,
    STUCK_IN_ITERATION_0,
    fatrop_solver,
    solver_inputs,
    stage_ocp,
)

from rattle6d import deadline as dl
from rattle6d.deadline_worker import DeadlineWorker


@pytest.fixture(scope="module")
def fatrop_problem():
    nlp, bounds = stage_ocp()
    return fatrop_solver(nlp), bounds


@pytest.fixture
def worker():
    w = DeadlineWorker()
    yield w
    w.close()


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except (FileNotFoundError, ProcessLookupError):  # gone, or going while read
        return False


def _gone(pid: int, timeout_s: float = 10.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if not _alive(pid):
            return True
        time.sleep(0.01)
    return False


def _quiet(**inputs):
    """``fatrop`` solve with fd 2 closed (its NaN warnings)."""
    os.dup2(os.open(os.devnull, os.O_WRONLY), 2)
    return _SOLVER[0](**inputs)


_SOLVER: list = []


def test_calls_equal_in_process_calls_bitwise_in_one_child(worker, fatrop_problem):
    solver, bounds = fatrop_problem
    inputs = solver_inputs(bounds, FEASIBLE)
    expected = {k: np.array(v, dtype=float, order="F") for k, v in solver(**inputs).items()}
    iterations = solver.stats()["iter_count"]
    worker.register_function(solver)
    worker.start()
    pid = worker.pid
    for _ in range(5):
        outcome = worker.call_function(solver, 10.0, **inputs)
        assert outcome.completed, outcome.message
        assert outcome.value.stats["iter_count"] == iterations
        for name, value in expected.items():
            assert outcome.value.outputs[name].tobytes() == value.tobytes(), name
    assert worker.pid == pid  # no fork per call


def test_a_call_after_others_gives_the_bits_of_a_first_call(fatrop_problem):
    """What makes one worker equal to a fork per call: the nlpsol keeps no state."""
    solver, bounds = fatrop_problem
    shifted = {**FEASIBLE, "target": 0.55}
    first = dl.call_function(solver, 10.0, **solver_inputs(bounds, shifted))
    w = DeadlineWorker()
    try:
        w.call_function(solver, 10.0, **solver_inputs(bounds, FEASIBLE))
        after = w.call_function(solver, 10.0, **solver_inputs(bounds, shifted))
    finally:
        w.close()
    assert after.value.outputs["x"].tobytes() == first.value.outputs["x"].tobytes()


def test_a_stuck_call_is_abandoned_and_the_next_one_forks_again(worker, fatrop_problem):
    solver, bounds = fatrop_problem
    _SOLVER[:] = [solver]
    worker.call(int, 5.0)
    stuck_pid = worker.pid
    t0 = time.perf_counter()
    outcome = worker.call(_quiet, 0.5, **solver_inputs(bounds, STUCK_IN_ITERATION_0))
    assert outcome.timed_out and outcome.message == "no result within 0.5 s"
    assert 0.5 <= time.perf_counter() - t0 < 5.0
    assert worker.pid is None and _gone(stuck_pid)
    ok = worker.call_function(solver, 10.0, **solver_inputs(bounds, FEASIBLE))
    assert ok.completed and ok.value.stats["success"]
    assert worker.pid not in (None, stuck_pid)


def test_failures_in_the_child_are_reported_and_the_worker_recovers(worker):
    def raises():
        raise ValueError("no such plan")

    def dies():
        faulthandler.disable()
        os.kill(os.getpid(), signal.SIGSEGV)

    for fn in (raises, dies, os.getpid):
        worker.register(fn)
    failed = worker.call(raises, 5.0)
    assert (
        failed.status is dl.DeadlineStatus.FAILED and failed.message == "ValueError: no such plan"
    )
    pid = worker.pid
    assert worker.call(os.getpid, 5.0).value == pid  # still the same child
    crashed = worker.call(dies, 5.0)
    assert crashed.status is dl.DeadlineStatus.FAILED
    assert "died" in crashed.message and _gone(pid)
    assert worker.call(os.getpid, 5.0).value == worker.pid != pid


def test_an_unknown_function_forks_a_child_that_knows_it(worker):
    assert worker.call(os.getpid, 5.0).completed
    first = worker.pid

    def other():
        return "other"

    assert worker.call(other, 5.0).value == "other"
    assert worker.pid != first and _gone(first)
    assert worker.call(os.getpid, 5.0).value == worker.pid  # both known now


def test_ctrl_c_while_waiting_raises_at_once_and_kills_the_child(worker):
    worker.call(os.getpid, 5.0)
    pid = worker.pid
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        worker.call(_sleep, 20.0)
    timer.join()
    assert time.perf_counter() - t0 < 5.0
    assert worker.pid is None and _gone(pid)


def _sleep():
    time.sleep(30.0)


def test_close_and_garbage_collection_end_the_child():
    w = DeadlineWorker()
    w.start()
    pid = w.pid
    w.close()
    assert _gone(pid)
    w = DeadlineWorker()
    w.start()
    pid = w.pid
    del w
    gc.collect()
    assert _gone(pid)
    assert dl.wait_for_children(30.0)


def test_budgets_are_checked(worker):
    with pytest.raises(dl.DeadlineError, match="budget_s"):
        worker.call(int, 0.0)
