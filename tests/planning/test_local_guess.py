"""The CasADi PD rollout equals the numpy one it replaces on cold starts."""

import numpy as np
import pytest

from rattle6d.dynamics.free_flyer import FreeFlyerDynamics
from rattle6d.planning.local.guess import pd_rollout, pd_rollout_function
from rattle6d.planning.local.model import InformationModel

CASES = {
    "granite": (
        np.r_[0.1, -0.2, 0.3, 0.01, 0.0, -0.02],
        np.r_[0.4, 0.1, -0.5, 0, 0, 0],
        np.r_[31.4, 0.0, -0.11, 0.98],
        np.r_[0.4, 0.4, 0.04],
        3,
    ),
    "iss": (
        np.r_[0, 0, 0, 0.1, -0.2, 0.05, 0.97, 0.01, 0, 0, 0, 0.01, 0],
        np.r_[0.3, 0.2, 0.1, 0, 0, 0.3, 0.95, np.zeros(6)],
        np.r_[15.3, 0.01, -0.02, 0.03, 0.3, 0.35, 0.32, 0.01, -0.01, 0.005],
        np.r_[0.4, 0.4, 0.4, 0.04, 0.04, 0.04],
        6,
    ),
}


@pytest.mark.parametrize("mode", ["granite", "iss"])
def test_pd_rollout_function_matches_numpy(mode):
    x0, target, named, u_max, nv = CASES[mode]
    if mode == "iss":
        x0[3:7] /= np.linalg.norm(x0[3:7])
        target[3:7] /= np.linalg.norm(target[3:7])
    model = InformationModel(FreeFlyerDynamics(mode, "named"), np.full(nv, 0.002))
    dt, n, period = 0.3, 12, 4.0
    states, inputs = pd_rollout(model, x0, target, named, named, u_max, dt, n, period)
    x_fn, u_fn = pd_rollout_function(model, dt, n, period)(x0, target, named, named, u_max)
    np.testing.assert_allclose(np.asarray(u_fn).T, inputs, atol=1e-12)
    np.testing.assert_allclose(np.asarray(x_fn).T, states[1:], atol=1e-12)
    assert np.any(np.abs(inputs) >= u_max - 1e-12)  # the saturation is exercised
