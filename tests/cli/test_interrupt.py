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


def test_a_signal_swallowed_before_an_inner_block_is_still_seen():
    """What CasADi does (the interrupt caught inside a call) before the run's own block."""
    import os

    from rattle6d.cli.interrupt import Interrupts

    with pytest.raises(KeyboardInterrupt):
        with Interrupts():
            try:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(1.0)  # the handler runs here
            except KeyboardInterrupt:
                pass  # swallowed, as a solver does
            with Interrupts() as inner, pytest.raises(KeyboardInterrupt):
                inner.check()  # the inner block's check sees it
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_exit_code_survives_cpythons_record_of_a_caught_interrupt(tmp_path):
    """Under ``python -m``, an interrupt caught after a string exec() must not end in SIGINT."""
    (tmp_path / "interrupt_probe.py").write_text(
        "import rattle6d.cli.command as command\n"
        "import rattle6d.cli.entry as entry\n"
        "def interrupted_main():\n"
        "    try:\n"
        "        exec('raise KeyboardInterrupt', {})\n"
        "    except KeyboardInterrupt:\n"
        "        return 130\n"
        "command.main = interrupted_main\n"
        "entry.run()\n"
    )
    proc = subprocess.run(
        [sys.executable, "-m", "interrupt_probe"], cwd=tmp_path, capture_output=True, text=True
    )
    assert proc.returncode == 130, (proc.returncode, proc.stderr)


def test_a_library_that_catches_the_interrupt_and_fails_on_it_still_exits_130(monkeypatch):
    """As trimesh's import does: it catches the KeyboardInterrupt and raises a TypeError."""
    import argparse
    import os

    from rattle6d.cli import command

    def swallowing(_args):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)  # the handler raises here
        except BaseException as err:  # what the library does
            raise TypeError("unsupported operand type(s) for |") from err
        return 0

    parser = argparse.ArgumentParser()
    parser.set_defaults(func=swallowing, command="run")
    monkeypatch.setattr(command, "build_parser", lambda: parser)
    assert command.main([]) == 130
