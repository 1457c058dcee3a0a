import pytest

from rattle6d.exceptions import SettingsError
from rattle6d.model.mode import GRANITE, ISS
from rattle6d.planning.local.settings import LocalPlannerSettings
from rattle6d.planning.local.strategy import resolve_strategy


def test_defaults_follow_the_paper_and_resolve_by_mode():
    s = LocalPlannerSettings()
    assert (s.dt_s, s.horizon_steps, s.replan_period_s) == (0.3, 40, 12.0)
    g, i = resolve_strategy(s, GRANITE, 4), resolve_strategy(s, ISS, 10)
    assert (g.formulation, g.info_steps, g.presolve_gamma_zero) == ("exact", 40, False)
    assert (i.formulation, i.info_steps, i.presolve_gamma_zero) == ("projected", 20, True)
    assert i.directions == 3 and g.directions == 4
    # converged solves by default (one plan per 12 s replan period)
    assert g.cold_iteration_cap is None and g.warm_iteration_cap is None
    capped = resolve_strategy(LocalPlannerSettings(cold_iteration_cap=20), GRANITE, 4)
    assert capped.cold_iteration_cap == 20
    # informative solves: capped on the projected form only, unless set
    assert (i.info_max_iter, g.info_max_iter) == (100, s.max_iter)
    assert resolve_strategy(LocalPlannerSettings(info_max_iter=90), ISS, 10).info_max_iter == 90
    assert resolve_strategy(LocalPlannerSettings(max_iter=40), ISS, 10).info_max_iter == 40


def test_relative_weights_default_to_the_authors_and_name_unknowns_zero():
    s = LocalPlannerSettings()
    assert list(s.relative_weights(GRANITE)) == [30.0, 3.0, 3.0, 10.0]
    assert list(s.relative_weights(ISS)) == [50.0, 0, 0, 0, 20.0, 20.0, 20.0, 0, 0, 0]
    given = LocalPlannerSettings(info_weights={"cx": 2.0})
    assert list(given.relative_weights(GRANITE)) == [0.0, 2.0, 0.0, 0.0]


@pytest.mark.parametrize(
    "field, value, match",
    [
        ("solver", "snopt", "solver must be one of fatrop, ipopt"),
        ("criterion", "T", "criterion must be one of A, D, E"),
        ("info_horizon_steps", 41, "info_horizon_steps must be <= horizon_steps = 40"),
        ("formulation", "x", "formulation must be one of exact, projected, auto"),
        ("warm_iteration_cap", 0, "warm_iteration_cap must be >= 1"),
        ("cold_capped_passes", -1, "cold_capped_passes must be >= 0"),
        ("cold_iteration_cap", -1, "cold_iteration_cap must be >= 0"),
        ("info_max_iter", 201, "info_max_iter must be <= max_iter = 200"),
        ("info_max_iter", 0, "info_max_iter must be >= 1"),
        ("cold_capped_mu_init", 0.0, "cold_capped_mu_init must be > 0"),
        ("info_weights", {"mass": 1.0}, "info_weights.mass is not allowed here"),
        ("horizon_steps", 1, "horizon_steps must be >= 2"),
    ],
)
def test_bad_settings_raise(field, value, match):
    with pytest.raises(SettingsError, match=match):
        LocalPlannerSettings(**{field: value})
