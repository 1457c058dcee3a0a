import pytest

from rattle6d.exceptions import PlanningError
from rattle6d.planning.local_settings import LocalPlannerConfig, config_from_scenario
from rattle6d.scenario import load_scenario


def test_defaults_follow_the_paper():
    cfg = LocalPlannerConfig()
    assert (cfg.dt_s, cfg.horizon_steps) == (0.3, 40)
    assert cfg.resolved_formulation == "exact"
    assert LocalPlannerConfig(mode="iss").resolved_formulation == "projected"
    assert cfg.resolved_cold_iteration_cap == 20
    assert LocalPlannerConfig(mode="iss").resolved_cold_iteration_cap is None
    assert LocalPlannerConfig(cold_iteration_cap=0).resolved_cold_iteration_cap is None


@pytest.mark.parametrize(
    "field, value",
    [
        ("solver", "snopt"),
        ("criterion", "T"),
        ("info_horizon_steps", 41),
        ("formulation", "x"),
        ("warm_iteration_cap", 0),
        ("cold_capped_passes", -1),
        ("cold_iteration_cap", -1),
        ("cold_capped_mu_init", 0.0),
    ],
)
def test_bad_settings_raise(field, value):
    with pytest.raises(PlanningError):
        LocalPlannerConfig(**{field: value})


def test_adapter_reads_scenario():
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "scenarios" / "granite_short.toml"
    scenario = load_scenario(path)
    cfg = config_from_scenario(scenario, solver="ipopt")
    assert cfg.mode.name == "granite" and cfg.solver == "ipopt"
    assert cfg.dt_s == scenario.local_planner.dt_s
    assert cfg.velocity_max_mps == scenario.limits.velocity_mps
    assert cfg.force_bounds().shape == (2,) and cfg.torque_bounds().shape == (1,)
