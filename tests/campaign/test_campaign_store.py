"""The Parquet table of runs: exact round trip, atomic rewrites, rows of any shape; row columns."""

from __future__ import annotations

import json

import pytest

from rattle6d.campaign import CampaignSpec, Mode, plan_campaign
from rattle6d.campaign.rows import (
    RunStatus,
    campaign_keys,
    failed_row,
    flatten_summary,
    row_fingerprint,
    summary_of,
    summary_row,
)
from rattle6d.campaign.store import RUNS_FILE, RunStore, read_runs, write_runs
from rattle6d.exceptions import CampaignError

SUMMARY = {
    "scenario": "granite_short",
    "seed": 3,
    "status": "reached",
    "overrides": ["run.time_limit_s=8"],
    "time_to_goal_s": 10.900000000000002,
    "fuel_Ns": 0.1 + 0.2,
    "theta_std": {"m": 0.41, "Izz": 7.8e-3},
    "nees": None,
    "fallbacks": {"nmpc": 0, "local_plan": 2},
    "events": [{"time_s": 1.5, "event": "hold"}],
    "wall_time_s": 2.5,
}


@pytest.fixture(scope="module")
def plan():
    spec = CampaignSpec(
        "store",
        ("granite_short",),
        (3, 4),
        (Mode.INFO,),
        grid=(("local_planner.gamma.gamma0", (5, 20.5)), ("local_planner.criterion", ("A", "D"))),
    )
    return plan_campaign(spec, check=False)


def test_a_summary_becomes_dotted_columns_and_its_exact_json(plan):
    task = plan.tasks[0]
    row = {**campaign_keys(plan, task), **summary_row(task, SUMMARY)}
    assert row["theta_std.Izz"] == 7.8e-3 and row["fallbacks.local_plan"] == 2
    assert json.loads(row["events"]) == SUMMARY["events"]
    assert "scenario_file" not in row and row["status"] == "reached" and row["error"] is None
    assert summary_of(row) == SUMMARY
    assert row["set.local_planner.gamma.gamma0"] == 5.0  # numbers as numbers ...
    assert row["set.local_planner.criterion"] == '"A"'  # ... other values as TOML text
    assert row["overrides"] == list(task.overrides) and row["mode"] == "info"
    assert flatten_summary({"x": float("nan")}) == {"x": None}


def test_rows_of_any_shape_round_trip_bit_for_bit(tmp_path, plan):
    ok = {**campaign_keys(plan, plan.tasks[0]), **summary_row(plan.tasks[0], SUMMARY)}
    ok["worker"] = "tcp://127.0.0.1:1"
    bad = {
        **campaign_keys(plan, plan.tasks[1]),
        **failed_row(plan.tasks[1], RunStatus.FAILED, "ValueError: boom", "Traceback ..."),
    }
    other = {**ok, "run_id": "x" * 16, "theta_std.cz": -0.0, "fallbacks.nmpc": 1.5}
    write_runs(tmp_path / RUNS_FILE, [ok, bad, other])
    back = read_runs(tmp_path / RUNS_FILE)
    assert [r["run_id"] for r in back] == [ok["run_id"], bad["run_id"], "x" * 16]
    assert back[1]["status"] == "failed" and back[1]["time_to_goal_s"] is None
    assert back[1]["error"] == "ValueError: boom"
    for before, after in zip((ok, bad, other), back, strict=True):
        assert row_fingerprint({k: after[k] for k in before}) == row_fingerprint(before)
    assert back[2]["theta_std.cz"].hex() == (-0.0).hex()
    assert back[0]["fallbacks.nmpc"] == 0 and back[2]["fallbacks.nmpc"] == 1.5


def test_fingerprints_ignore_provenance_and_see_every_bit(plan):
    row = {**campaign_keys(plan, plan.tasks[0]), **summary_row(plan.tasks[0], SUMMARY)}
    moved = {**row, "worker": "elsewhere", "task_s": 9.0, "worker_pid": 1}
    moved["summary_json"] = json.dumps({**SUMMARY, "wall_time_s": 99.0})
    assert row_fingerprint(moved) == row_fingerprint(row)
    nudged = {**row, "fuel_Ns": row["fuel_Ns"] + 5e-17}
    assert nudged["fuel_Ns"] != row["fuel_Ns"]
    assert row_fingerprint(nudged) != row_fingerprint(row)
    assert row_fingerprint({**row, "theta_std.m": -0.0}) != row_fingerprint(
        {**row, "theta_std.m": 0.0}
    )


def test_the_store_writes_whole_tables_atomically_and_resumes(tmp_path, plan, monkeypatch):
    rows = [
        {**campaign_keys(plan, t), **summary_row(t, {**SUMMARY, "seed": t.seed})}
        for t in plan.tasks
    ]
    store = RunStore(tmp_path, [t.run_id for t in plan.tasks], flush_interval_s=3600)
    store.add(rows[2])  # the first row is written at once ...
    store.add(rows[0])  # ... the next waits for the interval
    assert [r["run_id"] for r in read_runs(store.path)] == [rows[2]["run_id"]]
    assert store.flush(force=True)
    assert [r["run_id"] for r in read_runs(store.path)] == [rows[0]["run_id"], rows[2]["run_id"]]

    import pyarrow.parquet as pq

    def broken(table, f, **kw):
        f.write(b"PAR1 half a table")
        raise OSError("disk full")

    monkeypatch.setattr(pq, "write_table", broken)
    store.add(rows[1])
    with pytest.raises(OSError, match="disk full"):
        store.flush(force=True)
    monkeypatch.undo()
    assert len(read_runs(store.path)) == 2  # the earlier table, intact
    assert [p.name for p in tmp_path.iterdir()] == [RUNS_FILE]  # no temporary file left

    again = RunStore(tmp_path, [t.run_id for t in plan.tasks])
    assert again.load() == 2 and again.get(rows[2]["run_id"])["seed"] == rows[2]["seed"]


def test_a_file_that_is_no_table_of_runs_is_one_clear_error(tmp_path):
    (tmp_path / RUNS_FILE).write_bytes(b"not parquet")
    with pytest.raises(CampaignError, match="not a readable table of runs"):
        RunStore(tmp_path).load()
