"""``rattle6d plan``: summary, JSON, --out, exit codes 0 / 1 / 2."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from rattle6d.cli.plan import add_plan_parser, plan_command
from rattle6d.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def run(argv):
    parser = argparse.ArgumentParser(prog="rattle6d")
    add_plan_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    assert args.func is plan_command
    return plan_command(args)


def test_json_summary_and_out_file(tmp_path, capsys):
    out = tmp_path / "plan.json"
    code = run(
        [
            "plan",
            str(SCENARIOS / "granite_short.toml"),
            "--seed",
            "2",
            "--json",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    for key in (
        "solved",
        "solve_time_s",
        "duration_s",
        "path_length_m",
        "min_clearance_m",
        "waypoints",
    ):
        assert key in summary
    assert summary["solved"] is True and summary["seed"] == 2
    # the raw plan stops inside the goal region, the smoothed one goes on to its centre
    tolerance = load_scenario(SCENARIOS / "granite_short.toml").goal.tolerance_m
    assert summary["smoothing"]["length_m"] <= summary["smoothing"]["raw_length_m"] + tolerance
    assert len(summary["waypoints"][0]) == 4  # x, y, vx, vy
    full = json.loads(out.read_text())
    assert full["scenario"] == "granite_short"
    assert full["waypoints"] == summary["waypoints"]
    assert len(full["durations_s"]) == len(full["states"]) - 1


def test_text_summary(capsys):
    assert run(["plan", str(SCENARIOS / "granite_short.toml"), "--planner", "rrt"]) == 0
    text = capsys.readouterr().out
    for label in ("solved", "solve time", "waypoints", "duration", "path length", "min clearance"):
        assert label in text


def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys):
    assert run(["plan", str(tmp_path / "missing.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "scenario file not found" in err
    bad = tmp_path / "bad.toml"
    bad.write_text(
        (SCENARIOS / "granite_payload.toml")
        .read_text()
        .replace("tolerance_m = 0.05", "tolerance_m = -1")
    )
    assert run(["plan", str(bad)]) == 2
    assert "goal.tolerance_m must be > 0, got -1" in capsys.readouterr().err


def test_refused_start_exits_2(tmp_path, capsys):
    # the start point is on the table but the robot + payload would overhang it
    text = (
        (SCENARIOS / "granite_payload.toml")
        .read_text()
        .replace("position_m = [0.0, 0.6]", "position_m = [0.0, -0.75]")
    )
    path = tmp_path / "overhang.toml"
    path.write_text(text)
    assert run(["plan", str(path), "--json"]) == 2
    err = capsys.readouterr().err
    assert "start.position_m [0.0, -0.75]: the robot volume" in err and "is not free" in err


def test_unsolved_exits_1(tmp_path, capsys):
    text = (
        (SCENARIOS / "granite_payload.toml").read_text()
        + """
[[world.obstacles]]
type = "box"
center_m = [0.0, 0.1]
size_m = [2.2, 0.04]
"""
    )
    path = tmp_path / "walled.toml"
    path.write_text(text.replace("[[world.keep_in]]", "[[world.keep_in]]", 1))
    assert run(["plan", str(path), "--time-limit", "0.3", "--json"]) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["solved"] is False and "cut off" in summary["message"]


@pytest.mark.parametrize("arg", [["--time-limit", "-1"], ["--seed", "0"], ["--planner", "prm"]])
def test_bad_arguments_are_refused_by_argparse(arg):
    with pytest.raises(SystemExit) as err:
        run(["plan", str(SCENARIOS / "granite_payload.toml"), *arg])
    assert err.value.code == 2
