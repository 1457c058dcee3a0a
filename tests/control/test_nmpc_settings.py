"""Controller settings: validation, layouts, and the adapter from a scenario."""

from __future__ import annotations

import numpy as np
import pytest

from rattle6d.control import (
    ControlSettingsError,
    CostWeights,
    NmpcSettings,
    nmpc_settings_from_scenario,
)
from rattle6d.scenario.settings import ControllerSettings, Limits, TrackingWeights


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("horizon_steps", 0, "horizon_steps must be a positive integer"),
        ("dt_s", -0.1, "dt_s must be finite and > 0"),
        ("time_budget_s", float("nan"), "time_budget_s must be finite and > 0"),
        ("force_limit_N", (0.3, 0.0, 0.3), "force_limit_N must be three finite bounds > 0"),
        ("torque_limit_Nm", (0.03, 0.03), "torque_limit_Nm must be three finite bounds > 0"),
        ("max_qp_iterations", 0, "max_qp_iterations must be >= 1"),
    ],
)
def test_bad_settings_raise_one_line_errors(field, value, match):
    with pytest.raises(ControlSettingsError, match=match):
        NmpcSettings(**{field: value})


def test_layouts_of_weights_and_bounds():
    w = CostWeights(position=1, attitude=2, velocity=3, angular_velocity=4, force=5, torque=6)
    np.testing.assert_array_equal(w.state_diagonal("iss"), np.repeat([1, 2, 3, 4], 3))
    np.testing.assert_array_equal(w.state_diagonal("granite"), [1, 1, 2, 3, 3, 4])
    np.testing.assert_array_equal(w.input_diagonal("granite"), [5, 5, 6])
    s = NmpcSettings(force_limit_N=(0.1, 0.2, 0.3), torque_limit_Nm=(0.01, 0.02, 0.03))
    np.testing.assert_array_equal(s.input_bound("iss"), [0.1, 0.2, 0.3, 0.01, 0.02, 0.03])
    np.testing.assert_array_equal(s.input_bound("granite"), [0.1, 0.2, 0.03])


def test_settings_from_the_scenario_sections():
    controller = ControllerSettings(
        rate_hz=10.0,
        horizon_steps=15,
        dt_s=0.2,
        weights=TrackingWeights(position=7.0, terminal=3.0),
    )
    s = nmpc_settings_from_scenario(controller, Limits(), max_qp_iterations=50)
    assert s.horizon_steps == 15 and s.dt_s == 0.2 and s.max_qp_iterations == 50
    assert s.weights.position == 7.0 and s.weights.terminal == 3.0
    assert s.force_limit_N == (0.85, 0.41, 0.41) and s.torque_limit_Nm == (0.085, 0.041, 0.041)
    assert s.time_budget_s == pytest.approx(0.05)


def test_single_blas_thread_is_restored_after_a_step(dynamics, tracking_models):
    from rattle6d.control import RtiController
    from rattle6d.control.blas_threads import SingleBlasThread

    limiter = SingleBlasThread()
    assert limiter.active  # numpy's wheels ship OpenBLAS
    getters = [get for _, get in limiter._libs]
    before = [get() for get in getters]
    seen = []

    class Spy(RtiController):
        def _solve(self, *args):
            seen.append([get() for get in getters])
            return super()._solve(*args)

    ctl = Spy(dynamics["granite"], NmpcSettings(horizon_steps=4), tracking_models["granite"])
    x = np.zeros(6)
    assert ctl.step(x, np.zeros((5, 6)), np.zeros((4, 3)), np.r_[31.4, 0, -0.1, 1.0]).ok
    assert seen == [[1] * len(getters)]
    assert [get() for get in getters] == before
