"""Controller settings: validation, layouts, and the loop's controller from a scenario."""

from __future__ import annotations

import numpy as np
import pytest
from nmpc_helpers import LIMITS

from rattle6d.control import NmpcSettings
from rattle6d.dynamics.tracking_weights import TrackingWeights
from rattle6d.exceptions import SettingsError
from rattle6d.model.limits import Limits


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("horizon_steps", 0, "horizon_steps must be >= 1"),
        ("dt_s", -0.1, "dt_s must be > 0"),
        ("time_budget_s", float("nan"), "time_budget_s must be a number, not nan"),
        ("rate_hz", float("inf"), "rate_hz must be finite"),
        ("max_qp_iterations", 0, "max_qp_iterations must be >= 1"),
    ],
)
def test_bad_settings_raise_one_line_errors(field, value, match):
    with pytest.raises(SettingsError, match=match):
        NmpcSettings(**{field: value})


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"force_body_N": (0.3, 0.0, 0.3)}, r"force_body_N\[1\] must be > 0"),
        ({"torque_body_Nm": (0.03, 0.03)}, "torque_body_Nm must have length 3"),
        ({"velocity_mps": float("inf")}, "velocity_mps must be finite"),
    ],
)
def test_bad_limits_raise_one_line_errors(kwargs, match):
    with pytest.raises(SettingsError, match=match):
        Limits(**kwargs)


def test_layouts_of_weights_and_bounds():
    w = TrackingWeights(
        position=1, attitude=2, velocity=3, angular_velocity=4, force=5, torque=6, terminal=1
    )
    np.testing.assert_array_equal(w.state_diagonal("iss"), np.repeat([1, 2, 3, 4], 3))
    np.testing.assert_array_equal(w.state_diagonal("granite"), [1, 1, 2, 3, 3, 4])
    np.testing.assert_array_equal(w.input_diagonal("granite"), [5, 5, 6])
    lim = Limits(force_body_N=(0.1, 0.2, 0.3), torque_body_Nm=(0.01, 0.02, 0.03))
    np.testing.assert_array_equal(lim.wrench_bound("iss"), [0.1, 0.2, 0.3, 0.01, 0.02, 0.03])
    np.testing.assert_array_equal(lim.wrench_bound("granite"), [0.1, 0.2, 0.03])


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

    ctl = Spy(
        dynamics["granite"], NmpcSettings(horizon_steps=4), LIMITS, tracking_models["granite"]
    )
    x = np.zeros(6)
    assert ctl.step(x, np.zeros((5, 6)), np.zeros((4, 3)), np.r_[31.4, 0, -0.1, 1.0]).ok
    assert seen == [[1] * len(getters)]
    assert [get() for get in getters] == before
