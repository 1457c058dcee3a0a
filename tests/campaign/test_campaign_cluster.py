"""Campaigns on Dask: a LocalCluster and a real scheduler give the same rows, bit for bit.

The campaign is granite_short cut to 6 s, two gamma0 cells x two seeds x both
modes (8 runs). It is run on a 2-worker LocalCluster, on a real ``dask
scheduler`` with two ``dask worker`` processes started here on 127.0.0.1, with
one of those workers killed mid-campaign, interrupted and resumed, and with runs
that raise or kill their worker: every execution must give the rows of the
first one (all columns but the provenance ones, floats compared by their bits).
"""

from __future__ import annotations

import os
import signal

import dask
import pytest
from campaign_runners import crashing_runner, failing_runner
from dask_processes import DaskProcesses

import rattle6d
from rattle6d.campaign import (
    CampaignSpec,
    Mode,
    RunStatus,
    plan_campaign,
    read_runs,
    row_fingerprint,
    run_campaign,
    summary_of,
)
from rattle6d.campaign.rows import deterministic_part

SPEC = CampaignSpec(
    "cluster-test",
    ("granite_short",),
    (0, 1),
    (Mode.INFO, Mode.NOMINAL),
    overrides=("run.time_limit_s=6",),
    grid=(("local_planner.gamma.gamma0", (5.0, 20.0)),),
)


def fingerprints(rows) -> dict[str, dict]:
    return {r["run_id"]: row_fingerprint(r) for r in rows}


@pytest.fixture(scope="module")
def plan():
    return plan_campaign(SPEC)


@pytest.fixture(scope="module")
def reference(plan, tmp_path_factory):
    """The campaign on a 2-worker LocalCluster started by the campaign itself."""
    out = tmp_path_factory.mktemp("local")
    return run_campaign(plan, out, workers=2)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    procs = DaskProcesses(tmp_path_factory.mktemp("dask"), workers=2)
    try:
        procs.wait_for_workers(2)
        yield procs
    finally:
        procs.close()


def test_a_local_cluster_runs_every_run_once_and_reuses_its_solvers(reference, plan, tmp_path):
    rows = reference.rows
    assert reference.complete and reference.executed == len(plan.tasks) == 8
    assert reference.failed == 0 and reference.skipped == 0
    assert [r["run_id"] for r in rows] == [t.run_id for t in plan.tasks]
    assert {r["status"] for r in rows} == {"timeout"}  # 6 s are too short for the goal
    assert len({r["worker"] for r in rows}) == 2 and {r["blas_threads"] for r in rows} == {"1"}
    assert sum(r["solver_cache_hit"] for r in rows) >= len(rows) - 2  # one build per worker
    assert {r["set.local_planner.gamma.gamma0"] for r in rows} == {5.0, 20.0}
    on_disk = read_runs(reference.path)
    assert fingerprints(on_disk) == fingerprints(rows)
    # the same run in this process, without any cache, gives the same summary
    task = plan.tasks[-1]
    direct = rattle6d.run(
        rattle6d.load_scenario(task.scenario, task.overrides), seed=task.seed, nominal=True
    )
    assert task.mode is Mode.NOMINAL
    row = rows[-1]
    assert row_fingerprint({"s": deterministic_part(direct.summary)}) == row_fingerprint(
        {"s": deterministic_part(summary_of(row))}
    )


def test_a_real_scheduler_with_two_worker_processes_gives_identical_rows(
    reference, plan, cluster, tmp_path
):
    outcome = run_campaign(plan, tmp_path, scheduler=cluster.address)
    assert outcome.complete and outcome.failed == 0
    assert {r["worker"] for r in outcome.rows} <= set(_workers(cluster.address))
    assert fingerprints(outcome.rows) == fingerprints(reference.rows)


def test_an_interrupted_campaign_resumes_without_rerunning_finished_runs(
    reference, plan, cluster, tmp_path
):
    def stop_after_three(row, counts):
        if counts.done == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(plan, tmp_path, scheduler=cluster.address, progress=stop_after_three)
    first = read_runs(tmp_path / "runs.parquet")
    assert len(first) == 3
    resumed = run_campaign(plan, tmp_path, scheduler=cluster.address)
    assert resumed.skipped == 3 and resumed.executed == len(plan.tasks) - 3 and resumed.complete
    kept = {r["run_id"]: r for r in resumed.rows}
    for row in first:  # the same execution, not a second one
        assert kept[row["run_id"]]["started_unix"] == row["started_unix"]
        assert kept[row["run_id"]]["worker_pid"] == row["worker_pid"]
    assert fingerprints(resumed.rows) == fingerprints(reference.rows)
    again = run_campaign(plan, tmp_path, scheduler=cluster.address)
    assert again.executed == 0 and again.skipped == len(plan.tasks)


def test_a_run_that_raises_is_a_failed_row_and_the_campaign_goes_on(
    reference, plan, cluster, tmp_path
):
    outcome = run_campaign(plan, tmp_path, scheduler=cluster.address, runner=failing_runner)
    assert outcome.complete and outcome.failed == 2  # seed 1, info, in both cells
    ref = fingerprints(reference.rows)
    for row in outcome.rows:
        if row["seed"] == 1 and row["mode"] == "info":
            assert row["status"] == RunStatus.FAILED.value
            assert row["error"] == "RuntimeError: injected failure second line"
            assert "failing_runner" in row["traceback"] and row.get("time_to_goal_s") is None
            assert summary_of(row) is None
        else:
            assert row_fingerprint(row) == ref[row["run_id"]]
    retried = run_campaign(plan, tmp_path, scheduler=cluster.address, retry_failed=True)
    assert retried.executed == 2 and retried.failed == 0
    assert fingerprints(retried.rows) == ref


def test_a_worker_killed_mid_campaign_loses_no_run(reference, plan, tmp_path):
    (tmp_path / "dask").mkdir()
    procs = DaskProcesses(tmp_path / "dask", workers=2)
    try:
        procs.wait_for_workers(2)
        killed = {}

        def start(counts, client):
            killed["client"] = client

        def kill_a_busy_worker(row, counts):
            if killed.get("pid") is not None:
                return
            client = killed["client"]
            busy = [a for a, keys in client.processing().items() if keys and a != row["worker"]]
            address = busy[0] if busy else row["worker"]
            pid = client.run(os.getpid, workers=[address])[address]
            os.kill(pid, signal.SIGKILL)
            killed.update(pid=pid, address=address, after=counts.done)

        outcome = run_campaign(
            plan,
            tmp_path / "out",
            scheduler=procs.address,
            on_start=start,
            progress=kill_a_busy_worker,
        )
        assert killed["after"] == 1
        assert sum(p.poll() is not None for p in procs.workers) == 1  # one worker is gone
        assert outcome.complete and outcome.failed == 0
        late = [r for r in outcome.rows if r["worker"] == killed["address"]]
        assert len(late) <= 1  # at most the row that came in before the kill
        assert fingerprints(outcome.rows) == fingerprints(reference.rows)
    finally:
        procs.close()


def test_a_run_that_kills_its_worker_is_a_crashed_row(reference, plan, tmp_path):
    # One retry: the run that kills every worker it lands on ends crashed, while a run
    # that only shared the dying worker's queue is re-run elsewhere.
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        outcome = run_campaign(plan, tmp_path, workers=2, runner=crashing_runner)
    assert outcome.complete and outcome.failed == 1
    ref = fingerprints(reference.rows)
    for row in outcome.rows:
        if row["status"] == RunStatus.CRASHED.value:
            assert (row["seed"], row["mode"], row["cell"]) == (1, "nominal", 0)
            assert row["error"].startswith("KilledWorker:")
        else:
            assert row_fingerprint(row) == ref[row["run_id"]]
    again = run_campaign(plan, tmp_path, workers=2)  # a crashed run is not re-run by itself
    assert again.executed == 0 and again.failed == 1


def _workers(address: str) -> list[str]:
    from distributed import Client

    with Client(address, timeout="30s") as client:
        return list(client.scheduler_info(n_workers=-1)["workers"])


def test_a_result_lost_with_its_worker_is_run_again_not_recorded_as_failed(plan):
    """A future that ends without a result or an exception is resubmitted."""
    from rattle6d.campaign import driver

    class Future:
        def __init__(self, status):
            self.status = status

        def exception(self):
            return None

    task = plan.tasks[0]
    assert driver._outcome(Future("lost"), task) is driver._LOST
    assert driver._outcome(Future("error"), task) is driver._LOST
    assert driver._outcome(Future("cancelled"), task) is None
