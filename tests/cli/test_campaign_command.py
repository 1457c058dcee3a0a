"""``rattle6d campaign`` as a user meets it: one command, its files, a resume, bad input."""

from __future__ import annotations

import json

import pytest

from rattle6d.campaign import read_runs
from rattle6d.cli import main

COMMAND = [
    "campaign",
    "--scenario",
    "granite_short",
    "--seeds",
    "1",
    "--set",
    "run.time_limit_s=6",
    "--grid",
    "local_planner.gamma.gamma0=[5.0, 20.0]",
    "--workers",
    "2",
    "--quiet",
]


def test_one_command_runs_summarises_and_resumes(tmp_path, capsys):
    out = tmp_path / "c"
    figure = tmp_path / "sweep.svg"
    assert main([*COMMAND, "--out", str(out), "--figure", str(figure)]) == 0
    printed = capsys.readouterr().out
    rows = read_runs(out / "runs.parquet")
    assert len(rows) == 4 and {r["mode"] for r in rows} == {"info", "nominal"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == summary["recorded"] == 4 and summary["failed"] == 0
    info = [g for g in summary["groups"] if g["mode"] == "info"]
    assert [g["settings"] for g in info] == [
        {"local_planner.gamma.gamma0": 5.0},
        {"local_planner.gamma.gamma0": 20.0},
    ]
    assert all(g["compared_to"] == {"cell": g["cell"], "mode": "nominal"} for g in info)
    assert set(info[0]["change_pct"]) >= {"variance/m", "variance/Izz", "fuel_Ns"}
    assert figure.read_text().startswith("<?xml") and "vs nominal" in printed
    assert printed.count("[local_planner.gamma.gamma0=") == 4

    loud = [a for a in COMMAND if a != "--quiet"]
    assert main([*loud, "--out", str(out)]) == 0  # everything recorded: nothing runs
    err = capsys.readouterr().err
    assert "all 4 runs already recorded" in err
    assert [r["started_unix"] for r in read_runs(out / "runs.parquet")] == [
        r["started_unix"] for r in rows
    ]
    assert (out / "summary.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["campaign"], "give a campaign spec or at least one --scenario"),
        (["campaign", "nothing_here"], "campaign file not found"),
        (["campaign", "--scenario", "granite_short", "--grid", "run.time_limit_s=5"], "list"),
        (
            ["campaign", "--scenario", "granite_short", "--figure", "x.jpg"],
            "figure file must end in .pdf, .svg, .png",
        ),
        (
            ["campaign", "--scenario", "granite_short", "--set", "run.time_limit_s=-1"],
            "run.time_limit_s must be",
        ),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, message):
    assert main([*args, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and err[0].startswith("rattle6d campaign: error:")
    assert not (tmp_path / "o").exists()


def test_modes_are_checked_by_the_parser(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["campaign", "--scenario", "granite_short", "--modes", "info,fast"])
    assert stop.value.code == 2 and "must be info, nominal" in capsys.readouterr().err
