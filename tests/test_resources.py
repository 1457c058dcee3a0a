"""Shipped URDFs and scenarios: found by name, from a checkout and from an installed wheel."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

import rattle6d
from rattle6d import resources
from rattle6d.exceptions import Rattle6dError, ScenarioError
from rattle6d.model.spec import URDF_DIR
from rattle6d.resources import (
    scenario_path,
    scenarios_dir,
    shipped_scenario_names,
    shipped_scenarios,
    urdf_dir,
)
from rattle6d.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
URDFS = sorted(p.name for p in (ROOT / "urdf").glob("*.urdf"))
SCENARIOS = sorted(p.stem for p in (ROOT / "scenarios").glob("*.toml"))
ZONES = sorted(p.name for p in (ROOT / "scenarios" / "zones").glob("*.json"))


def test_the_repository_ships_what_the_tests_below_expect():
    assert "astrobee.urdf" in URDFS and len(URDFS) >= 4
    assert {"granite_payload", "granite_short", "iss_jpm_cargo"} <= set(SCENARIOS)
    assert ZONES == ["iss_keepin.json", "iss_keepout.json"]


def test_folders_hold_the_repository_files():
    assert URDF_DIR == urdf_dir()
    assert sorted(p.name for p in urdf_dir().glob("*.urdf")) == URDFS
    assert sorted(p.stem for p in scenarios_dir().glob("*.toml")) == SCENARIOS
    assert sorted(p.name for p in (scenarios_dir() / "zones").glob("*.json")) == ZONES
    for name in URDFS:
        assert (urdf_dir() / name).read_bytes() == (ROOT / "urdf" / name).read_bytes()


def test_shipped_scenarios_give_name_and_the_tomls_description():
    pairs = shipped_scenarios()
    assert [n for n, _ in pairs] == SCENARIOS == list(shipped_scenario_names())
    for name, description in pairs:
        data = tomllib.loads((ROOT / "scenarios" / f"{name}.toml").read_text())
        assert description == data["description"]
        assert description and "\n" not in description


def test_scenario_path_by_name_with_or_without_suffix_and_by_path(tmp_path, monkeypatch):
    shipped = scenarios_dir() / "granite_short.toml"
    assert scenario_path("granite_short") == shipped
    assert scenario_path("granite_short.toml") == shipped
    assert (
        scenario_path(ROOT / "scenarios" / "granite_short.toml")
        == ROOT / "scenarios" / "granite_short.toml"
    )
    # A file in the working directory wins over the shipped scenario of the same name.
    monkeypatch.chdir(tmp_path)
    local = tmp_path / "granite_short.toml"
    local.write_text(shipped.read_text().replace('name = "granite_short"', 'name = "mine"'))
    assert scenario_path("granite_short.toml") == Path("granite_short.toml")
    assert load_scenario("granite_short.toml").name == "mine"
    assert load_scenario("granite_short").name == "granite_short"


def test_unknown_names_and_missing_paths_list_the_shipped_scenarios(tmp_path):
    for bad in ("granite_paylod", "granite_paylod.toml", tmp_path / "none.toml", ""):
        with pytest.raises(ScenarioError, match="scenario file not found") as err:
            scenario_path(bad)
        text = str(err.value)
        assert "\n" not in text
        assert ", ".join(SCENARIOS) in text
    with pytest.raises(ScenarioError, match="no shipped scenario of that name"):
        load_scenario("granite_paylod")
    with pytest.raises(ScenarioError, match="scenario file not found"):
        scenario_path(tmp_path)  # a folder is not a scenario file


def test_load_scenario_by_name_equals_loading_the_file():
    for name in ("granite_payload", "iss_jpm_cargo"):
        by_name = rattle6d.load_scenario(name)
        by_file = load_scenario(ROOT / "scenarios" / f"{name}.toml")
        assert by_name.name == by_file.name == name
        assert by_name.start == by_file.start and by_name.goal == by_file.goal
        assert by_name.world == by_file.world and by_name.robot == by_file.robot
    assert len(rattle6d.load_scenario("iss_jpm_cargo").world.keep_in) > 0  # zones/ found


def test_package_data_is_preferred_then_the_checkout(tmp_path, monkeypatch):
    installed = tmp_path / "site" / "rattle6d" / "data"
    (installed / "urdf").mkdir(parents=True)
    monkeypatch.setattr(resources.importlib.resources, "files", lambda _pkg: installed)
    assert urdf_dir() == installed / "urdf"
    assert scenarios_dir() == ROOT / "scenarios"  # not in the package data: the checkout's
    monkeypatch.setattr(resources, "_CHECKOUT", tmp_path / "elsewhere")
    with pytest.raises(Rattle6dError, match="shipped scenarios/ folder is missing"):
        scenarios_dir()


# -- the wheel ------------------------------------------------------------------------------

SOURCE_ITEMS = (
    "pyproject.toml",
    "setup.py",
    "README.md",
    "LICENSE",
    "rattle6d",
    "urdf",
    "scenarios",
)

INSTALLED_CHECK = """
import json, rattle6d
from rattle6d.resources import scenarios_dir, shipped_scenarios, urdf_dir
s = rattle6d.load_scenario("iss_jpm_cargo")
print(json.dumps({"package": rattle6d.__file__, "urdf": str(urdf_dir()),
                  "scenarios": str(scenarios_dir()), "names": [n for n, _ in shipped_scenarios()],
                  "keep_in": len(s.world.keep_in), "source": str(s.source)}))
"""


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel built from a copy of the sources (no stale build/ folder of the checkout)."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    src.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")
    for item in SOURCE_ITEMS:
        if (ROOT / item).is_dir():
            shutil.copytree(ROOT / item, src / item, ignore=ignore)
        elif (ROOT / item).exists():
            shutil.copy2(ROOT / item, src / item)
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            str(src),
            "--no-deps",
            "-q",
            "-w",
            str(tmp / "dist"),
        ],
        check=True,
        timeout=300,
        capture_output=True,
    )
    (whl,) = (tmp / "dist").glob("rattle6d-*.whl")
    return whl


@pytest.mark.packaging
def test_wheel_carries_code_urdfs_scenarios_and_zones(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {f"rattle6d/data/urdf/{n}" for n in URDFS} <= names
    assert {f"rattle6d/data/scenarios/{n}.toml" for n in SCENARIOS} <= names
    assert {f"rattle6d/data/scenarios/zones/{n}" for n in ZONES} <= names
    modules = {p.relative_to(ROOT).as_posix() for p in (ROOT / "rattle6d").rglob("*.py")}
    assert modules <= names, sorted(modules - names)  # every subpackage is discovered
    assert not any(n.startswith(("tests/", "tools/")) for n in names)
    assert any(n.startswith("rattle6d-") and n.endswith("/LICENSE") for n in names)


@pytest.mark.packaging
def test_installed_wheel_runs_from_another_directory(wheel, tmp_path):
    site = tmp_path / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "--no-index",
            "-q",
            "--target",
            str(site),
            str(wheel),
        ],
        check=True,
        timeout=300,
        capture_output=True,
    )
    cwd = tmp_path / "elsewhere"
    cwd.mkdir()
    env = {**os.environ, "PYTHONPATH": str(site), "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    out = subprocess.run(
        [sys.executable, "-c", INSTALLED_CHECK],
        cwd=cwd,
        env=env,
        check=True,
        timeout=300,
        capture_output=True,
        text=True,
    ).stdout
    info = json.loads(out.splitlines()[-1])
    assert Path(info["package"]).is_relative_to(site)  # the wheel's copy, not the checkout
    assert Path(info["urdf"]) == site / "rattle6d" / "data" / "urdf"
    assert Path(info["scenarios"]) == site / "rattle6d" / "data" / "scenarios"
    assert info["names"] == SCENARIOS
    assert info["keep_in"] > 0 and Path(info["source"]).is_relative_to(site)
    script = site / "bin" / "rattle6d"  # the console script, as a user runs it
    model = subprocess.run(
        [sys.executable, str(script), "model", "granite_payload", "--json"],
        cwd=cwd,
        env=env,
        timeout=300,
        capture_output=True,
        text=True,
    )
    assert model.returncode == 0, model.stderr
    assert json.loads(model.stdout)["mass"] == pytest.approx(31.368, abs=5e-4)
    assert list(cwd.iterdir()) == []
