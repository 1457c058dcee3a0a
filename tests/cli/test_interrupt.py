"""Ctrl-C, with real signals at moments swept over a run: exit 130, no traceback, no half run.

Each case starts ``python -m rattle6d run`` in a fresh process (its own imports,
setup, solves) and sends SIGINT after a delay; a generous ``wait`` timeout would
fail a run that ignored the signal (it is not a timing measurement).
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import pytest

# from the first imports (0.2 s) through setup and the solves (the interpreter's own
# start-up, before any of rattle6d runs, is out of its reach)
DELAYS_S = (0.2, 0.4, 1.0, 2.0, 3.5, 5.0)


@pytest.mark.parametrize("delay_s", DELAYS_S)
def test_ctrl_c_anywhere_exits_130_and_leaves_an_earlier_run_intact(tmp_path, delay_s):
    out = tmp_path / "run"
    out.mkdir()
    earlier = {"scenario": "earlier", "complete": True}
    (out / "summary.json").write_text(json.dumps(earlier))
    (out / "log.npz").write_bytes(b"earlier log")
    proc = subprocess.Popen(
        [sys.executable, "-m", "rattle6d", "run", "granite_short", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(delay_s)
    proc.send_signal(signal.SIGINT)
    try:
        _stdout, stderr = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail(f"SIGINT at {delay_s} s did not stop the run")
    if proc.returncode == 0:  # the run had finished before the signal: a complete new run
        summary = json.loads((out / "summary.json").read_text())
        assert summary["scenario"] == "granite_short"
        return
    assert proc.returncode == 130, (proc.returncode, stderr[-500:])
    assert "Traceback" not in stderr and "interrupted" in stderr.splitlines()[-1]
    assert json.loads((out / "summary.json").read_text()) == earlier  # left intact
    assert (out / "log.npz").read_bytes() == b"earlier log"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no temporary left
