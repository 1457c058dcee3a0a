"""The command line as a user meets it: catalogue, overrides, exports, re-plots, bad input."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import rattle6d
from rattle6d.cli import main
from rattle6d.exceptions import OutputError, ScenarioError
from rattle6d.files import write_folder_atomic
from rattle6d.resources import shipped_scenario_names


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "short"
    assert main(
        ["run", "granite_short", "--quiet", "--out", str(out), "--set", "run.time_limit_s=8"]
    ) in (0, 1)
    return out


def test_catalogue_lists_every_shipped_scenario_with_its_description(capsys):
    assert main(["scenarios", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert set(listed) == set(shipped_scenario_names())
    assert "JPM" in listed["iss_jpm_cargo"] and all(listed.values())


def test_overrides_are_validated_like_the_file_and_recorded(run_dir):
    s = rattle6d.load_scenario(
        "granite_short", ["local_planner.gamma.gamma0=5", "run.time_limit_s=8"]
    )
    assert s.local_planner.gamma.gamma0 == 5.0 and s.overrides[0] == "local_planner.gamma.gamma0=5"
    with pytest.raises(ScenarioError, match=r"local_planner\.gama"):
        rattle6d.load_scenario("granite_short", ["local_planner.gama.gamma0=5"])
    with pytest.raises(
        ScenarioError, match=r"controller.horizon_steps must be <= 500, got 1000000"
    ):
        rattle6d.load_scenario("granite_short", ["controller.horizon_steps=1000000"])
    with pytest.raises(ScenarioError, match=r"must look like section\.key=value"):
        rattle6d.load_scenario("granite_short", ["gamma0"])
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["overrides"] == ["run.time_limit_s=8"]
    assert summary["sim_time_s"] <= 8.0 + 1e-9


def test_changing_the_schedule_kind_drops_the_files_keys_of_the_old_kind():
    s = rattle6d.load_scenario("granite_short", ['local_planner.gamma.kind="constant"'])
    assert s.local_planner.gamma.kind == "constant" and s.local_planner.gamma.gamma0 == 20.0
    with pytest.raises(ScenarioError, match=r"gamma\.cutoff does not apply here"):
        rattle6d.load_scenario(
            "granite_short",
            ['local_planner.gamma.kind="constant"', "local_planner.gamma.cutoff=0.2"],
        )


def test_export_writes_the_time_series_with_units(run_dir, capsys):
    assert main(["export", str(run_dir), "--format", "csv"]) == 0
    rows = list(csv.DictReader((run_dir / "run.csv").open()))
    log = rattle6d.viz.RunLog.load_npz(run_dir / "log.npz")
    assert len(rows) == len(log.t_s)
    assert float(rows[-1]["true_x_m"]) == pytest.approx(log.x_true[-1, 0])
    assert float(rows[-1]["est_Izz_kgm2"]) == pytest.approx(log.theta_est[-1, 3])
    assert main(["export", str(run_dir), "--format", "parquet"]) == 0
    import pyarrow.parquet as pq

    table = pq.read_table(run_dir / "run.parquet")
    np.testing.assert_array_equal(table.column("t_s").to_numpy(), log.t_s)
    assert table.schema.metadata[b"scenario"] == b"granite_short"


def test_plot_re_draws_a_saved_run_in_the_format_asked(run_dir, tmp_path):
    assert main(["plot", str(run_dir), "--format", "pdf", "--out", str(tmp_path)]) == 0
    for name in ("estimates.pdf", "trajectory.pdf"):
        assert (tmp_path / name).read_bytes()[:5] == b"%PDF-"


def test_out_is_checked_before_the_run(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert main(["run", "granite_short", "--out", str(blocker)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is a file; give a folder" in err
    assert blocker.read_text() == "not a folder"


def test_run_folder_is_replaced_as_a_whole_or_left_intact(tmp_path):
    out = tmp_path / "run"
    write_folder_atomic(out, lambda d: [(d / n).write_text("old") for n in ("a", "summary.json")])

    def half_then_fail(d: Path):
        (d / "log.npz").write_text("new")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_folder_atomic(out, half_then_fail)
    assert sorted(p.name for p in out.iterdir()) == ["a", "summary.json"]  # intact
    write_folder_atomic(out, lambda d: (d / "summary.json").write_text("new"))
    assert [p.name for p in out.iterdir()] == ["summary.json"]  # wholly replaced
    assert (out / "summary.json").read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # no temporary left
    with pytest.raises(OutputError, match="is a file"):
        write_folder_atomic(out / "summary.json", lambda d: None)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "nosuch"], "no shipped scenario of that name"),
        (["run", "granite_short", "--seed", "18446744073709551616"], "--seed: must be an integer"),
        (["run", "granite_short", "--set", "limits.velocity_mps=inf"], "must be finite"),
        (["run", "granite_short", "--set", "limits.flight_mode=[]"], "must be a string"),
        (
            ["run", "granite_short", "--set", "simulator.rate_hz=1e9"],
            "simulator.rate_hz must be <= 10000",
        ),
        (
            ["run", "granite_short", "--set", "controller.rate_hz=1000"],
            "controller.rate_hz must divide",
        ),
        (
            ["plan", "granite_short", "--set", "local_planner.dt_s=inf"],
            "local_planner.dt_s must be finite",
        ),
        (["view", "/nonexistent"], "no log.npz here"),
        (["export", "/nonexistent"], "no log.npz here"),
    ],
)
def test_bad_input_is_one_line_exit_two(argv, message, capsys):
    with pytest.raises(SystemExit) if "--seed" in argv else _no_raise():
        code = main(argv)
        assert code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


class _no_raise:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_corrupt_summary_given_to_view_is_a_clean_error(tmp_path, capsys, run_dir):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "log.npz").write_bytes((run_dir / "log.npz").read_bytes())
    (bad / "summary.json").write_text("{not json")
    assert main(["view", str(bad)]) == 2
    assert "not a run summary" in capsys.readouterr().err


def test_version_and_module_entry_point(capsys):
    import subprocess
    import sys

    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0 and rattle6d.__version__ in capsys.readouterr().out
    run = subprocess.run(
        [sys.executable, "-m", "rattle6d", "scenarios"], capture_output=True, text=True, check=True
    )
    assert "granite_payload" in run.stdout
