"""Solver calls under a wall-time budget (rattle6d.deadline).

The pathological problem (``deadline_problems``) is a fatrop multiple-shooting NLP
whose KKT matrix turns NaN at the start or after a restoration step: fatrop then
never returns (no iteration cap, callback or Ctrl-C stops it). On its feasible
input the same built solver converges in a few iterations.
"""

from __future__ import annotations

import faulthandler
import os
import signal
import threading
import time

import numpy as np
import pytest
from deadline_problems import (
    FEASIBLE,
    STUCK_AFTER_RESTORATION,
    STUCK_IN_ITERATION_0,
    STUCK_IN_RESTORATION,
    fatrop_solver,
    iteration_rows,
    logged_solve,
    solver_inputs,
    stage_ocp,
)

from rattle6d import deadline as dl
from rattle6d.exceptions import Rattle6dError


@pytest.fixture(scope="module")
def fatrop_problem():
    nlp, bounds = stage_ocp()
    return fatrop_solver(nlp), bounds


def _children() -> list[int]:
    pid, found = os.getpid(), []
    for tid in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{tid}/children") as f:
            found += [int(c) for c in f.read().split()]
    return found


def _no_children_left() -> bool:
    return dl.wait_for_children(30.0) and _children() == []


def _silenced(function):
    """Run ``function`` with fd 2 sent to /dev/null (CasADi's NaN warnings)."""

    def call(**inputs):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
        return {k: np.array(v) for k, v in function(**inputs).items()}

    return call


def test_feasible_case_converges_and_equals_the_in_process_call_bitwise(fatrop_problem):
    solver, bounds = fatrop_problem
    inputs = solver_inputs(bounds, FEASIBLE)
    plain = solver(**inputs)
    plain_stats = solver.stats()
    in_process = dl.call_function(solver, None, **inputs)
    assert in_process.completed and in_process.budget_s is None
    forked = [dl.call_function(solver, 10.0, **inputs) for _ in range(5)]  # a 10 Hz loop
    assert plain_stats["success"]
    for outcome in forked:
        assert outcome.completed, outcome.message
        assert outcome.value.stats["success"]
        assert outcome.value.stats["iter_count"] == plain_stats["iter_count"]
        assert set(outcome.value.outputs) == set(plain)
        for name, value in plain.items():
            expected = np.array(value, dtype=float, order="F")
            assert outcome.value.outputs[name].tobytes() == expected.tobytes(), name
            assert in_process.value.outputs[name].tobytes() == expected.tobytes(), name
    x = forked[0].value.outputs["x"].ravel()
    assert x[-2] == pytest.approx(0.7, abs=1e-5)  # it reached the target (1e-9 |m| offset)
    assert _no_children_left()


@pytest.mark.parametrize(
    ("case", "rows_before_the_hang"),
    [
        (STUCK_IN_ITERATION_0, ["0"]),
        (STUCK_IN_RESTORATION, ["0", "1", "2", "3r", "4r"]),
        (STUCK_AFTER_RESTORATION, ["0", "1", "2", "3r", "4r", "5r", "5"]),
    ],
)
def test_pathological_solve_is_abandoned_at_the_budget(case, rows_before_the_hang, tmp_path):
    """fatrop's iteration log shows where it hangs: iteration 0, restoration, after it."""
    nlp, bounds = stage_ocp()
    solver = fatrop_solver(nlp, print_level=5)
    log = tmp_path / "fatrop.log"
    outcome = dl.run_with_deadline(logged_solve, 0.5, solver, solver_inputs(bounds, case), log)
    assert outcome.timed_out
    assert outcome.value is None
    assert outcome.elapsed_s >= 0.5
    assert outcome.message == "no result within 0.5 s"
    assert iteration_rows(log.read_text()) == rows_before_the_hang
    assert _no_children_left()


def test_the_pathological_solve_does_not_end_by_itself():
    """Four times the budget and an iteration cap of 1 do not end it either."""
    nlp, bounds = stage_ocp()
    capped = fatrop_solver(nlp, "stuck_capped", max_iter=1)
    inputs = solver_inputs(bounds, STUCK_IN_ITERATION_0)
    assert dl.run_with_deadline(_silenced(capped), 2.0, **inputs).timed_out
    # the same capped solver on the feasible case stops at its cap at once (fatrop
    # counts the iteration that reached the cap: max_iter + 1)
    stopped = dl.call_function(capped, 10.0, **solver_inputs(bounds, FEASIBLE))
    assert stopped.completed
    assert not stopped.value.stats["success"] and stopped.value.stats["iter_count"] == 2
    assert _no_children_left()


def test_deadline_holds_when_called_from_a_worker_thread(fatrop_problem):
    solver, bounds = fatrop_problem
    results = {}

    def work():
        results["stuck"] = dl.run_with_deadline(
            _silenced(solver), 0.5, **solver_inputs(bounds, STUCK_IN_ITERATION_0)
        )
        results["ok"] = dl.call_function(solver, 10.0, **solver_inputs(bounds, FEASIBLE))

    thread = threading.Thread(target=work)
    thread.start()
    thread.join(60.0)
    assert not thread.is_alive()
    assert results["stuck"].timed_out
    expected = np.array(solver(**solver_inputs(bounds, FEASIBLE))["x"], dtype=float)
    assert results["ok"].value.outputs["x"].tobytes() == expected.tobytes()
    assert _no_children_left()


def _interrupt_after(delay_s: float) -> threading.Timer:
    timer = threading.Timer(delay_s, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def test_ctrl_c_during_a_stuck_solve_raises_at_once(fatrop_problem):
    """Were the SIGINT swallowed, the call would return TIMED_OUT after 20 s instead."""
    solver, bounds = fatrop_problem
    timer = _interrupt_after(0.3)
    with pytest.raises(KeyboardInterrupt):
        dl.run_with_deadline(_silenced(solver), 20.0, **solver_inputs(bounds, STUCK_IN_ITERATION_0))
    timer.join()
    assert _no_children_left()


def test_ctrl_c_caught_by_the_call_is_reraised_in_process():
    """What CasADi does with a SIGINT during a solve: caught, and the call returns."""
    finished = []

    def swallowing():
        try:
            time.sleep(20.0)
        except KeyboardInterrupt:
            pass  # a solver catching the interrupt and returning normally
        finished.append(True)
        return "converged"

    timer = _interrupt_after(0.3)
    with pytest.raises(KeyboardInterrupt):
        dl.run_with_deadline(swallowing, None)
    timer.join()
    assert finished == [True]  # the call returned; the interrupt was re-raised after it
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_failures_in_the_child_are_reported_not_raised():
    def raises():
        raise ValueError("no such plan")

    failed = dl.run_with_deadline(raises, 5.0)
    assert failed.status is dl.DeadlineStatus.FAILED
    assert failed.message == "ValueError: no such plan"

    def segfault():
        faulthandler.disable()  # no crash dump of pytest's handler in the log
        os.kill(os.getpid(), signal.SIGSEGV)

    crashed = dl.run_with_deadline(segfault, 5.0)
    assert crashed.status is dl.DeadlineStatus.FAILED
    assert f"signal {int(signal.SIGSEGV)}" in crashed.message
    unpicklable = dl.run_with_deadline(lambda: lambda: None, 5.0)
    assert unpicklable.status is dl.DeadlineStatus.FAILED
    assert "pickle" in unpicklable.message
    assert _no_children_left()


@pytest.mark.parametrize("budget", [0.0, -1.0, float("nan"), float("inf"), "soon"])
def test_bad_budgets_are_rejected(budget):
    with pytest.raises(dl.DeadlineError, match="budget_s") as err:
        dl.run_with_deadline(int, budget)
    assert isinstance(err.value, Rattle6dError)
