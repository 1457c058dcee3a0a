"""What a worker process does with one run: load, run, and turn the outcome into a row.

Runs in a Dask worker (or any process). The first call keeps built local
planners for the rest of the process's life
(:func:`rattle6d.loop.solver_cache.enable_planner_cache`), so the runs a worker
gets for the same scenario and settings skip the NLP builds. CasADi Functions
with free symbols do not pickle: only the task (plain data) and the row travel.

One run at a time per process: the local planner forks its solves
(:mod:`rattle6d.deadline`), which is safe from one solving thread only, so a
worker started with more threads still runs its tasks one after the other.
Anything a run raises becomes a ``failed`` row; it never reaches the scheduler.
"""

from __future__ import annotations

import os
import socket
import threading
import time
import traceback
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

from rattle6d.campaign.plan import RunTask, file_sha256
from rattle6d.campaign.rows import RunStatus, failed_row, summary_row

#: ``runner(scenario, seed, nominal) -> RunResult`` (default :func:`rattle6d.run`).
Runner = Callable[[Any, int, bool], Any]

_ONE_RUN = threading.Lock()
_SCENARIOS: OrderedDict[tuple, Any] = OrderedDict()
_MAX_SCENARIOS = 16


def execute_run(
    task: RunTask, runner: Runner | None = None, solver_cache: bool = True
) -> dict[str, Any]:
    """Run one task and return its row (never raises for a failing run).

    Args:
        task: The run.
        runner: Test hook replacing :func:`rattle6d.run`.
        solver_cache: Keep built local planners in this process (off: every run
            builds its own, as a lone run does).

    Returns:
        The row: ``run_id``, status, error, every summary figure, provenance.
    """
    with _ONE_RUN:
        t0, cpu0 = time.perf_counter(), _cpu_s()
        started = time.time()
        _setup_process(solver_cache)
        hits_before = _cache_hits()
        try:
            scenario = _scenario(task)
            if runner is None:
                from rattle6d.loop import run as runner
            result = runner(scenario, seed=task.seed, nominal=task.mode.nominal)
            if task.log_dir is not None:
                result.write(task.log_dir, figures=False)
            row = summary_row(task, result.summary)
        except Exception as err:
            text = " ".join(str(err).split()) or "(no message)"
            row = failed_row(
                task, RunStatus.FAILED, f"{type(err).__name__}: {text}", traceback.format_exc()
            )
        row.update(_provenance(started, time.perf_counter() - t0, _cache_hits() > hits_before))
        row["task_cpu_s"] = _cpu_s() - cpu0
        return row


def _cpu_s() -> float:
    """CPU time of this process and its reaped children (the forked solves) [s]."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _scenario(task: RunTask):
    """The task's scenario (kept per process: loading checks the robot at both ends)."""
    from rattle6d.exceptions import CampaignError
    from rattle6d.resources import scenario_path
    from rattle6d.scenario import load_scenario

    path = scenario_path(task.scenario)
    digest = file_sha256(path)
    if digest != task.scenario_sha256:
        raise CampaignError(
            f"{path} on this worker differs from the campaign's scenario file "
            f"(sha256 {digest[:12]} != {task.scenario_sha256[:12]}); give workers the same files"
        )
    key = (str(path), digest, task.overrides)
    scenario = _SCENARIOS.get(key)
    if scenario is None:
        scenario = _SCENARIOS[key] = load_scenario(path, task.overrides)
        while len(_SCENARIOS) > _MAX_SCENARIOS:
            _SCENARIOS.popitem(last=False)
    return scenario


def _setup_process(solver_cache: bool) -> None:
    from rattle6d.loop.solver_cache import DEFAULT_MAX_ENTRIES, LOCAL_PLANNERS

    wanted = DEFAULT_MAX_ENTRIES if solver_cache else 0
    if LOCAL_PLANNERS.max_entries != wanted:
        LOCAL_PLANNERS.configure(wanted)


def _cache_hits() -> int:
    from rattle6d.loop.solver_cache import LOCAL_PLANNERS

    return LOCAL_PLANNERS.stats.hits


def _provenance(started_unix: float, task_s: float, cache_hit: bool) -> dict[str, Any]:
    from rattle6d import __version__

    try:
        from distributed import get_worker

        worker = get_worker().address
    except (ImportError, ValueError):
        worker = "local"
    return {
        "worker": worker,
        "host": socket.gethostname(),
        "worker_pid": os.getpid(),
        "started_unix": started_unix,
        "task_s": task_s,
        "solver_cache_hit": cache_hit,
        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
        "rattle6d_version": __version__,
    }


def dask_setup(worker: Any = None) -> None:
    """Worker start-up (``dask worker --preload rattle6d.campaign.worker``): Ctrl-C ignored.

    A Ctrl-C at the terminal reaches every process of its group; the campaign's
    driver handles it (records the rows, closes the cluster), so the workers it
    started must not die of it half-way through a run.
    """
    import signal

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def warm_up() -> int:
    """Import the run's modules in this process (before the first run); returns the pid."""
    import rattle6d.loop.api
    import rattle6d.loop.rattle
    import rattle6d.scenario  # noqa: F401

    return os.getpid()
