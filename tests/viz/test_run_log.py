"""RunLog: exact NPZ round trip, validation, atomic writes that fail leave nothing behind."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rattle6d.exceptions import Rattle6dError
from rattle6d.viz import RunLog, VizError, write_atomic
from rattle6d.viz.run_log import FORMAT_VERSION


def _fields_equal(a: RunLog, b: RunLog) -> None:
    for f in dataclasses.fields(RunLog):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        if isinstance(va, np.ndarray):
            assert va.dtype == vb.dtype == np.float64, f.name
            assert va.shape == vb.shape, f.name
            assert np.array_equal(va, vb, equal_nan=True), f.name
        else:
            assert type(va) is type(vb) and va == vb, f.name


@pytest.mark.parametrize("case", ["granite_case", "iss_case"])
def test_npz_round_trip_is_exact(case, request, tmp_path):
    _, _, log = request.getfixturevalue(case)
    assert np.isnan(log.x_meas).any()  # dropouts survive the trip
    path = log.save_npz(tmp_path / "run" / "log.npz")
    back = RunLog.load_npz(path)
    _fields_equal(log, back)
    assert back.final == log.final
    assert [p.name for p in tmp_path.joinpath("run").iterdir()] == ["log.npz"]


def test_granite_positions_lie_in_the_table_plane(granite_case):
    _, _, log = granite_case
    pos = log.positions_true_m
    assert pos.shape == (len(log.t_s), 3)
    assert np.all(pos[:, 2] == 0.0)
    assert np.array_equal(pos[:, :2], log.x_true[:, :2])


def test_final_matches_summary_keys(granite_case):
    _, _, log = granite_case
    final = log.final
    assert set(final) == {"theta_est", "theta_std", "theta_true"}
    assert list(final["theta_std"]) == list(log.param_names)
    assert final["theta_true"]["m"] == pytest.approx(log.theta_true[-1, 0])


def test_bad_shapes_and_mode_give_one_line_errors(granite_case):
    _, _, log = granite_case
    with pytest.raises(VizError, match=r"RunLog.x_true must have shape \(301, 6\)"):
        dataclasses.replace(log, x_true=log.x_true[:, :5])
    with pytest.raises(VizError, match=r"RunLog\.mode must be one of"):
        dataclasses.replace(log, mode="orbit")
    with pytest.raises(VizError, match="local_plan_t0_s"):
        dataclasses.replace(log, local_plan_t0_s=log.local_plan_t0_s[:-1])
    with pytest.raises(VizError, match="non-decreasing"):
        dataclasses.replace(log, t_s=log.t_s[::-1])
    with pytest.raises(VizError, match="must be numeric"):
        dataclasses.replace(log, gamma=["a"] * len(log.t_s))
    assert issubclass(VizError, Rattle6dError)


def test_empty_plans_are_allowed(granite_case):
    _, _, log = granite_case
    bare = dataclasses.replace(
        log,
        global_plan_positions=np.zeros((0, 3)),
        global_waypoints=np.zeros((0, 3)),
        local_plans=np.zeros((0, 41, 3)),
        local_plan_t0_s=np.zeros(0),
    )
    assert bare.local_plans.shape == (0, 41, 3)


def test_arrays_are_read_only(granite_case):
    _, _, log = granite_case
    with pytest.raises(ValueError):
        log.t_s[0] = 1.0


def test_load_rejects_missing_foreign_and_old_files(granite_case, tmp_path):
    _, _, log = granite_case
    with pytest.raises(VizError, match="run log not found"):
        RunLog.load_npz(tmp_path / "nope.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(VizError, match="not a run log NPZ"):
        RunLog.load_npz(tmp_path / "junk.npz")
    np.savez(tmp_path / "old.npz", format_version=np.array(FORMAT_VERSION + 1))
    with pytest.raises(VizError, match="format_version must be"):
        RunLog.load_npz(tmp_path / "old.npz")
    np.savez(tmp_path / "part.npz", format_version=np.array(FORMAT_VERSION), t_s=log.t_s)
    with pytest.raises(VizError, match="lacks mode"):
        RunLog.load_npz(tmp_path / "part.npz")


def test_failed_write_keeps_old_file_and_leaves_no_temp(tmp_path):
    target = tmp_path / "out.bin"
    target.write_bytes(b"old content")

    def half_then_fail(f):
        f.write(b"new partial")
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError, match="disk on fire"):
        write_atomic(target, half_then_fail)
    assert target.read_bytes() == b"old content"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.bin"]


def test_failed_npz_save_leaves_no_partial_file(granite_case, tmp_path, monkeypatch):
    _, _, log = granite_case

    def broken_savez(f, **arrays):
        f.write(b"PK\x03\x04 half a zip")
        raise OSError("No space left on device")

    monkeypatch.setattr(np, "savez", broken_savez)
    with pytest.raises(OSError, match="No space left"):
        log.save_npz(tmp_path / "log.npz")
    assert list(tmp_path.iterdir()) == []


def test_unwritable_folder_is_an_output_error(tmp_path):
    from rattle6d.exceptions import OutputError

    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(OutputError, match="cannot write"):
        write_atomic(blocker / "sub" / "a.png", lambda f: f.write(b"x"))
