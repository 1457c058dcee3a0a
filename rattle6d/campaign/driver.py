"""Running a campaign on Dask: a LocalCluster by default, any scheduler by its address.

The driver submits one task per run that the campaign folder does not hold yet
(:func:`rattle6d.campaign.worker.execute_run`), records each row as it arrives
(:class:`rattle6d.campaign.store.RunStore`) and reports progress. Workers are
processes with one thread each and one BLAS thread (the local planner forks its
solves). A worker that dies is replaced by the cluster and its task re-run
elsewhere; a run that kills every worker it is tried on (Dask's
``distributed.scheduler.allowed-failures``) becomes a ``crashed`` row, a run
that raises a ``failed`` row, and the campaign goes on either way.
"""

from __future__ import annotations

import logging
import os
import time
import uuid
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rattle6d.campaign.plan import CampaignPlan, RunTask
from rattle6d.campaign.rows import RunStatus, campaign_keys, failed_row
from rattle6d.campaign.store import RunStore
from rattle6d.exceptions import CampaignError

#: Environment of the worker processes a LocalCluster starts.
WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: Dask settings of the campaign: a worker holds one run at a time (a worker that dies
#: takes only its own run down, and no run waits behind another), and the workers'
#: stack sampler, which would only add load, is off.
DASK_CONFIG = {
    "distributed.scheduler.worker-saturation": 1.0,
    "distributed.worker.profile.enabled": False,
}


@dataclass
class Counts:
    """Progress of a campaign.

    Attributes:
        total: Runs of the campaign.
        skipped: Runs the folder already held.
        done: Runs finished in this session.
        failed: Of those, runs that failed or crashed.
        pending: Runs submitted in this session.
        started: ``time.monotonic()`` when the first run was submitted.
    """

    total: int
    skipped: int
    done: int = 0
    failed: int = 0
    pending: int = 0
    started: float = 0.0

    def eta_s(self) -> float | None:
        """Expected time to the last run at the rate so far [s] (``None`` before any)."""
        if not self.done:
            return None
        rate = self.done / max(time.monotonic() - self.started, 1e-9)
        return (self.pending - self.done) / rate


Progress = Callable[[dict[str, Any], Counts], None]


@dataclass(frozen=True)
class CampaignOutcome:
    """What a campaign left in its folder.

    Attributes:
        plan: The campaign.
        rows: The recorded row of every planned run, in the campaign's order.
        executed: Runs executed in this session.
        skipped: Runs found finished in the folder.
        path: The Parquet table.
    """

    plan: CampaignPlan
    rows: tuple[dict[str, Any], ...]
    executed: int
    skipped: int
    path: Path

    @property
    def failed(self) -> int:
        """Rows of runs that failed or crashed."""
        return sum(RunStatus(r["status"]).failed for r in self.rows)

    @property
    def complete(self) -> bool:
        """Every planned run has a row."""
        return len(self.rows) == len(self.plan.tasks)


def run_campaign(
    plan: CampaignPlan,
    out_dir: Path | str,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    fresh: bool = False,
    retry_failed: bool = False,
    progress: Progress | None = None,
    on_start: Callable[[Counts, Any], None] | None = None,
    runner: Callable | None = None,
    solver_cache: bool = True,
    flush_interval_s: float = 1.0,
) -> CampaignOutcome:
    """Run every run of ``plan`` that ``out_dir`` does not hold yet.

    Args:
        plan: The campaign (:func:`rattle6d.campaign.plan.plan_campaign`).
        out_dir: Campaign folder (``runs.parquet`` inside).
        scheduler: Address of a Dask scheduler (``tcp://HOST:PORT``); default: a
            LocalCluster on this machine.
        workers: Worker processes of the LocalCluster (default: the CPU count).
        fresh: Forget the rows already in the folder.
        retry_failed: Run again the runs whose rows say failed or crashed.
        progress: Called with each new row and the counts.
        on_start: Called with the counts and the Dask client before the first submission.
        runner: Test hook replacing :func:`rattle6d.run` in the workers.
        solver_cache: Workers keep their built local planners between runs.
        flush_interval_s: Least time between two writes of the table [s].

    Returns:
        The outcome (an interruption flushes the table, then re-raises).
    """
    from rattle6d import __version__
    from rattle6d.files import output_folder

    out = output_folder(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    store = RunStore(out, (t.run_id for t in plan.tasks), flush_interval_s)
    if fresh:
        store.path.unlink(missing_ok=True)
    else:
        store.load()

    def finished(task: RunTask) -> bool:
        row = store.get(task.run_id)
        if row is None or row.get("rattle6d_version") != __version__:
            return False
        return not (retry_failed and RunStatus(row["status"]).failed)

    pending = [t for t in plan.tasks if not finished(t)]
    counts = Counts(len(plan.tasks), len(plan.tasks) - len(pending), pending=len(pending))
    if pending:
        with dask_client(scheduler, workers) as client:
            if on_start is not None:
                on_start(counts, client)
            try:
                _execute(client, plan, pending, store, counts, progress, runner, solver_cache)
            finally:
                store.flush(force=True)
    store.flush(force=True)
    rows = tuple(r for t in plan.tasks if (r := store.get(t.run_id)) is not None)
    return CampaignOutcome(plan, rows, counts.done, counts.skipped, store.path)


def _execute(client, plan, pending, store, counts, progress, runner, solver_cache) -> None:
    from distributed import as_completed

    from rattle6d.campaign.worker import execute_run

    token = uuid.uuid4().hex[:8]  # a resubmitted run never meets an old result by its key
    counts.started = time.monotonic()
    futures = {}
    resubmitted: dict[str, int] = {}

    def submit(task: RunTask):
        again = resubmitted.get(task.run_id, 0)
        key = f"rattle6d-run-{task.run_id}-{token}" + (f"-{again}" if again else "")
        future = client.submit(execute_run, task, runner, solver_cache, key=key, pure=False)
        futures[future.key] = (future, task)
        return future

    for task in pending:
        submit(task)
    try:
        completed = as_completed([f for f, _ in futures.values()])
        for future in completed:
            _, task = futures.pop(future.key)
            outcome = _outcome(future, task)
            future.release()
            if outcome is _LOST and resubmitted.get(task.run_id, 0) < _RESUBMISSIONS:
                # The result went with its worker before it reached us: run it again.
                resubmitted[task.run_id] = resubmitted.get(task.run_id, 0) + 1
                completed.add(submit(task))
                continue
            if outcome is _LOST:
                outcome = _crashed(task, "the run's result was lost with its worker, three times")
            if outcome is None:
                continue  # cancelled (the scheduler went away): not recorded, re-run on resume
            row = {**campaign_keys(plan, task), **outcome}
            store.add(row)
            counts.done += 1
            counts.failed += RunStatus(row["status"]).failed
            if progress is not None:
                progress(row, counts)
    finally:
        if futures:
            client.cancel([f for f, _ in futures.values()])


#: A future whose result was lost with its worker (see :func:`_outcome`).
_LOST = object()
#: How often such a run is submitted again before it becomes a crashed row.
_RESUBMISSIONS = 3


def _crashed(task: RunTask, why: str) -> dict[str, Any]:
    from rattle6d import __version__

    row = failed_row(task, RunStatus.CRASHED, why, None)
    return {**row, "worker": None, "rattle6d_version": __version__}


def _outcome(future, task: RunTask) -> dict[str, Any] | object | None:
    """The worker's row, the row of a run that left none, or ``_LOST``."""
    from distributed import KilledWorker

    if future.status == "finished":
        return future.result()
    if future.status == "cancelled":
        return None
    if future.status != "error":
        return _LOST
    err = future.exception()
    if err is None:
        return _LOST
    if isinstance(err, KilledWorker):
        return _crashed(task, "KilledWorker: " + " ".join(str(err).split()))
    import traceback

    from rattle6d import __version__

    tb = "".join(traceback.format_tb(future.traceback())) if future.traceback() else None
    text = " ".join(str(err).split())
    row = failed_row(task, RunStatus.FAILED, f"{type(err).__name__}: {text}", tb)
    return {**row, "worker": None, "rattle6d_version": __version__}


@contextmanager
def dask_client(
    scheduler: str | None = None,
    workers: int | None = None,
    timeout_s: float = 60,
    connect_timeout_s: float = 20,
):
    """A Dask client: of the scheduler at ``scheduler``, else of a new LocalCluster.

    The LocalCluster has ``workers`` processes (default: the CPU count), one
    thread each, and :data:`WORKER_ENV` in their environment.

    Raises:
        CampaignError: The scheduler cannot be reached within ``connect_timeout_s``,
            has no worker within ``timeout_s``, or a worker runs more than one thread.
    """
    import dask
    from distributed import Client, LocalCluster

    cluster = None
    tracker_was_running = _resource_tracker_running()
    with dask.config.set(DASK_CONFIG):
        if scheduler is None:
            n = workers or os.cpu_count() or 1
            cluster = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",
                silence_logs=logging.ERROR,
                env=WORKER_ENV,
                preload=["rattle6d.campaign.worker"],  # its dask_setup: Ctrl-C is the driver's
            )
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout=f"{connect_timeout_s}s")
            except (OSError, TimeoutError) as err:
                raise CampaignError(
                    f"cannot reach the Dask scheduler at {scheduler} ({err}); give "
                    "--scheduler tcp://HOST:PORT of a running 'dask scheduler'"
                ) from None
        try:
            if cluster is None:
                _wait_for_workers(client, scheduler, timeout_s)
            check_workers(client)
            yield client
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
                if not tracker_was_running:
                    _stop_resource_tracker()


def _resource_tracker_running() -> bool:
    from multiprocessing import resource_tracker

    return getattr(resource_tracker._resource_tracker, "_pid", None) is not None


def _stop_resource_tracker() -> None:
    """Stop the helper process the cluster's worker processes started (it outlives them).

    Python's multiprocessing starts one resource tracker per process on the first
    spawned child and keeps it to the end; a campaign that started it leaves no
    process behind.
    """
    from multiprocessing import resource_tracker

    stop = getattr(resource_tracker._resource_tracker, "_stop", None)
    if stop is not None:
        try:
            stop()
        except (OSError, RuntimeError):
            pass


def _wait_for_workers(client, scheduler: str, timeout_s: float) -> None:
    try:
        client.wait_for_workers(1, timeout=timeout_s)
    except TimeoutError:
        raise CampaignError(
            f"the Dask scheduler at {scheduler} has no worker after {timeout_s:g} s; "
            "start some: dask worker " + scheduler + " --nthreads 1"
        ) from None


def check_workers(client) -> None:
    """Refuse workers with more than one thread (forked solves need one solving thread)."""
    info = client.scheduler_info(n_workers=-1)["workers"]
    many = {addr: w["nthreads"] for addr, w in info.items() if w.get("nthreads", 1) != 1}
    if many:
        addr, n = next(iter(many.items()))
        raise CampaignError(
            f"Dask worker {addr} runs {n} threads; rattle6d needs one thread per worker "
            "process (start workers with: dask worker SCHEDULER --nthreads 1 --nworkers N)"
        )
