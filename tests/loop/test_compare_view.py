"""`rattle6d compare` (parallel runs, paper-style table) and `rattle6d view`."""

import json
from pathlib import Path

import pytest

import rattle6d.viz
from rattle6d.cli import main
from rattle6d.cli.compare import comparison_table

ROOT = Path(__file__).resolve().parents[2]
SHORT = ROOT / "scenarios" / "granite_short.toml"


def test_comparison_table_percentages():
    def summary(std, err, t, fuel, reached=True):
        return {
            "theta_std": {"m": std},
            "theta_est": {"m": 10.0 + err},
            "theta_true": {"m": 10.0},
            "time_to_goal_s": t,
            "fuel_Ns": fuel,
            "reached_goal": reached,
        }

    info = [summary(1.0, 0.2, 11.0, 2.4), summary(1.0, 0.2, 11.0, 2.4)]
    nominal = [summary(2.0, 0.4, 10.0, 2.0), summary(2.0, 0.4, 10.0, 2.0, reached=False)]
    table = comparison_table(info, nominal)
    assert table["parameters"]["m"]["variance_change_pct"] == pytest.approx(-75.0)
    assert table["parameters"]["m"]["error_change_pct"] == pytest.approx(-50.0)
    assert table["time_to_goal_s"]["change_pct"] == pytest.approx(10.0)
    assert table["fuel_Ns"]["change_pct"] == pytest.approx(20.0)
    assert table["reached"] == {"info": 2, "nominal": 1, "runs": 2}


def test_compare_runs_both_modes_in_parallel(tmp_path, capsys):
    out = tmp_path / "cmp"
    assert main(["compare", str(SHORT), "--seeds", "1", "--jobs", "2", "--out", str(out)]) == 0
    data = json.loads((out / "compare.json").read_text())
    assert len(data["info_aware"]) == 1 and len(data["nominal"]) == 1
    assert data["info_aware"][0]["info_aware"] and not data["nominal"][0]["info_aware"]
    assert set(data["table"]["parameters"]) == {"m", "cx", "cy", "Izz"}
    assert (out / "compare.png").stat().st_size > 10_000
    assert "var change %" in capsys.readouterr().out


def test_view_serves_the_replay_and_prints_the_url(tmp_path, monkeypatch, capsys):
    assert main(["run", str(SHORT), "--quiet", "--out", str(tmp_path / "r")]) == 0
    served = {}

    def fake_forever(server, poll_s=1.0):
        served["url"] = server.url
        server.close()

    monkeypatch.setattr(rattle6d.viz, "serve_forever", fake_forever)
    assert main(["view", str(tmp_path / "r")]) == 0  # scenario file found from the summary
    assert served["url"].startswith("http://127.0.0.1") or "localhost" in served["url"]
    assert served["url"] in capsys.readouterr().out


def test_view_of_a_folder_without_a_run_is_one_line(tmp_path, capsys):
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no log.npz" in err[0]
