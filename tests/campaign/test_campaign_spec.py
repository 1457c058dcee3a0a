"""Campaign specs: TOML read with file/key errors, grid x cells expansion, run ids, TOML values."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from rattle6d.campaign import CampaignSpec, Mode, load_campaign, plan_campaign
from rattle6d.campaign.plan import expand_cells, run_id, toml_value
from rattle6d.exceptions import CampaignError
from rattle6d.resources import campaigns_dir, scenarios_dir
from rattle6d.scenario import load_scenario
from rattle6d.scenario.overrides import parse_override

ROOT = Path(__file__).resolve().parents[2]


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "c.toml"
    path.write_text(text)
    return path


def test_the_shipped_campaign_loads_by_name_and_plans_its_grid():
    spec = load_campaign("granite_gamma")
    assert spec.source == campaigns_dir() / "granite_gamma.toml"
    assert campaigns_dir() == ROOT / "scenarios" / "campaigns"
    plan = plan_campaign(spec)
    gammas, noises = (values for _, values in spec.grid)
    assert len(plan.cells) == len(gammas) * len(noises)
    assert len(plan.tasks) == len(plan.cells) * len(spec.seeds) * len(spec.modes)
    # every cell is compared with the gamma0 = 0 cell of the same noise
    for cell in plan.cells:
        ref = plan.reference_cell(cell)
        assert ref.value("local_planner.gamma.gamma0") == 0.0
        assert ref.value("simulator.sensors.velocity_noise_std_mps") == cell.value(
            "simulator.sensors.velocity_noise_std_mps"
        )


def test_a_full_spec_file_is_read_into_the_spec(tmp_path):
    text = (scenarios_dir() / "granite_short.toml").read_text()
    (tmp_path / "mine.toml").write_text(text.replace('"granite_short"', '"mine"'))
    path = write(
        tmp_path,
        """
name = "sweep"
scenarios = ["mine.toml", "granite_short"]
seeds = { first = 7, count = 3 }
modes = ["nominal"]
set = ["run.time_limit_s=20"]
compare_to = "none"
save_runs = true
[grid]
local_planner.gamma.gamma0 = [0, 5]
[[cells]]
controller.rate_hz = 5.0
[[cells]]
controller.rate_hz = 10.0
""",
    )
    spec = load_campaign(path)
    assert spec.name == "sweep" and spec.seeds == (7, 8, 9) and spec.modes == (Mode.NOMINAL,)
    assert spec.scenarios == (str((tmp_path / "mine.toml").resolve()), "granite_short")
    assert spec.overrides == ("run.time_limit_s=20",) and spec.compare_to is None
    assert spec.save_runs
    cells = expand_cells(spec)
    assert [c.overrides for c in cells] == [
        ("controller.rate_hz=5.0", "local_planner.gamma.gamma0=0"),
        ("controller.rate_hz=5.0", "local_planner.gamma.gamma0=5"),
        ("controller.rate_hz=10.0", "local_planner.gamma.gamma0=0"),
        ("controller.rate_hz=10.0", "local_planner.gamma.gamma0=5"),
    ]
    plan = plan_campaign(spec, log_root=tmp_path / "runs")
    assert len(plan.tasks) == spec.run_count == 2 * 4 * 3
    assert len({t.run_id for t in plan.tasks}) == len(plan.tasks)
    assert all(t.log_dir == str(tmp_path / "runs" / t.run_id) for t in plan.tasks)
    # the worker's scenario is the planned one, with the campaign's then the cell's overrides
    task = plan.tasks[-1]
    scenario = load_scenario(task.scenario, task.overrides)
    assert scenario.run.time_limit_s == 20 and scenario.controller.rate_hz == 10.0
    assert scenario.local_planner.gamma.gamma0 == 5


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('scenarios = ["granite_short"]\nseeds = 0', "seeds as a count must be in [1,"),
        ('scenarios = ["granite_short"]\nseeds = [1, 1]', "seeds must not repeat"),
        ('scenarios = ["granite_short"]\nseeds = [1, -2]', "seeds[1] must be an integer in"),
        ('scenarios = ["granite_short"]\nmodes = ["fast"]', "modes must be a list of info"),
        ('scenarios = ["granite_short"]\nseed = 3', "unknown key 'seed'"),
        ('scenarios = ["granite_short"]\n[grid]\nlocal_planner.dt_s = 0.3', "grid.local_planner"),
        ('scenarios = ["granite_short"]\n[grid]\nrun.time_limit_s = []', "non-empty list"),
        ('scenarios = ["granite_short"]\n[grid]\nrun.time_limit_s = [5, 5]', "not repeat"),
        ('scenarios = ["granite_short"]\nset = ["nothing"]', "set[0] is not an override"),
        ('scenarios = ["granite_short"]\ncompare_to = 3', "compare_to must be"),
        ("scenarios = []", "scenarios must be a non-empty list"),
        ('scenarios = ["granite_shrot"]', "no shipped scenario of that name"),
        ("scenarios = [", "not valid TOML"),
    ],
)
def test_bad_specs_name_the_file_the_key_and_what_is_allowed(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(CampaignError) as err:
        load_campaign(path)
    text = str(err.value)
    assert message in text and "\n" not in text
    assert str(path) in text or "granite_shrot" in text


@pytest.mark.parametrize(
    ("grid", "message"),
    [
        ("local_planner.gamma.gamma0 = [5, -1]", "local_planner.gamma.gamma0 must be >= 0"),
        ("local_planner.gama.gamma0 = [5]", "unknown key 'local_planner.gama'"),
        ("controller.rate_hz = [7.0]", "controller.rate_hz must divide simulator.rate_hz"),
    ],
)
def test_a_bad_cell_is_refused_before_any_run_with_the_scenario_loaders_words(
    tmp_path, grid, message
):
    spec = load_campaign(write(tmp_path, f'scenarios = ["granite_short"]\n[grid]\n{grid}\n'))
    with pytest.raises(CampaignError) as err:
        plan_campaign(spec)
    assert message in str(err.value) and str(spec.source) in str(err.value)
    assert "granite_short.toml" in str(err.value)  # the scenario file is named too


def test_compare_to_must_name_a_cell_of_the_grid(tmp_path):
    text = 'scenarios = ["granite_short"]\ncompare_to = { run.time_limit_s = 9 }\n'
    spec = load_campaign(write(tmp_path, text + "[grid]\nrun.time_limit_s = [5, 6]\n"))
    with pytest.raises(CampaignError, match="compare_to must name values of a grid or cell key"):
        plan_campaign(spec)


def test_repeated_runs_and_specs_built_in_code_are_refused():
    spec = CampaignSpec("twice", ("granite_short", "granite_short.toml"), (0,))
    with pytest.raises(CampaignError, match="repeats the run"):
        plan_campaign(spec, check=False)
    with pytest.raises(CampaignError, match="seeds must be integers"):
        CampaignSpec("x", ("granite_short",), (-1,))
    with pytest.raises(CampaignError, match="at least one scenario"):
        CampaignSpec("x", (), (0,))


def test_run_ids_follow_what_the_run_computes():
    a = run_id("abc", ("x=1",), Mode.INFO, 3)
    assert a == run_id("abc", ("x=1",), Mode.INFO, 3) and len(a) == 16
    others = [
        run_id("abd", ("x=1",), Mode.INFO, 3),
        run_id("abc", ("x=2",), Mode.INFO, 3),
        run_id("abc", ("x=1",), Mode.NOMINAL, 3),
        run_id("abc", ("x=1",), Mode.INFO, 4),
        run_id("abc", ("x=1", "y=1"), Mode.INFO, 3),
    ]
    assert len({a, *others}) == 6


TOML_VALUES = [0, -3, 0.1, 1e-5, 2.5e16, -0.0, True, "rrt", 'a "quoted" \\ name']
TOML_VALUES += [[0.4, 0.4, 0.4], [[1, 2]], {"m": 25.0, "cx": 0.0}, {"odd key": 1}, []]


@pytest.mark.parametrize("value", TOML_VALUES)
def test_toml_values_read_back_as_the_same_value(value):
    _, back = parse_override(f"k={toml_value(value)}")
    assert back == value and type(back) is type(value)
    if isinstance(value, float):
        assert math.copysign(1, back) == math.copysign(1, value)
