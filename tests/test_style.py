"""The tree is ruff-clean (lint and format) and no module grows past 400 lines."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TREES = ["rattle6d", "tests", "tools"]


def _ruff(*args: str) -> subprocess.CompletedProcess:
    exe = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(exe).exists():
        pytest.skip("ruff is not installed (pip install -e '.[test]')")
    return subprocess.run([exe, *args, *TREES], cwd=ROOT, capture_output=True, text=True)


def test_ruff_check_is_clean():
    run = _ruff("check", "--no-cache")
    assert run.returncode == 0, run.stdout + run.stderr


def test_ruff_format_is_clean():
    run = _ruff("format", "--check", "--no-cache")
    assert run.returncode == 0, run.stdout + run.stderr


def test_modules_stay_small_and_speak_of_the_project():
    for path in sorted((ROOT / "rattle6d").rglob("*.py")):
        text = path.read_text()
        lines = text.count("\n")
        assert lines < 400, f"{path.relative_to(ROOT)} has {lines} lines (keep modules < 400)"
        assert "fmt: skip" not in text, f"{path.relative_to(ROOT)} has a fmt: skip marker"
        for word in ("issue #", "FACTS.md"):
            assert word not in text, f"{path.relative_to(ROOT)} mentions {word!r}"
