"""An update leaving the numerical bound of the coordinates is projected, not refused."""

import numpy as np
from conftest import default_noise

from rattle6d.estimation.ekf import ParameterEkf
from rattle6d.estimation.ekf_core import ETA_BOUND
from rattle6d.estimation.settings import EkfSettings

PLAIN = EkfSettings(relinearisation_threshold=None, consistency_window_s=None)


def test_an_update_beyond_the_bound_is_projected_and_the_covariance_still_shrinks(granite_robot):
    ekf = ParameterEkf("granite", granite_robot.parameters, PLAIN, default_noise("granite"))
    ekf.update(np.zeros(3))  # initialised at rest
    eta = ekf._eta
    ekf.P[eta, eta] *= 1e10  # a covariance wide enough for any gain to overshoot
    wrench = np.array([0.3, 0.0, 0.0])
    ekf.predict(wrench, 0.016)
    # the twist the prior predicts, off by 20 sensor sigmas: a plain step leaves the bound
    y = ekf.twist + np.array([20 * np.sqrt(ekf.R[0, 0]), 0.0, 0.0])
    gain = (ekf.P @ ekf._h.T) @ np.linalg.inv(ekf._h @ ekf.P @ ekf._h.T + ekf.R)
    step = (gain @ (y - ekf._h @ ekf.z))[eta]
    assert np.max(np.abs(ekf.eta + step - ekf._prior_eta)) > ETA_BOUND
    before = np.trace(ekf.parameter_covariance)
    report = ekf.update(y)
    assert report.status == "updated"
    assert ekf.counters.bounded_updates == 1 and ekf.counters.rejected_outliers == 0
    assert np.max(np.abs(ekf.eta - ekf._prior_eta)) <= ETA_BOUND + 1e-12
    assert np.trace(ekf.parameter_covariance) < 0.5 * before  # refused, it would stay
    # the filter goes on learning: later measurements are used
    statuses = []
    for _ in range(20):
        ekf.predict(wrench, 0.016)
        statuses.append(ekf.update(ekf.twist).status)
    assert statuses.count("updated") == 20
