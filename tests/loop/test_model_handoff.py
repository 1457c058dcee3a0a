"""The hand-off schedule: every period, and early when the data reject the model's mass."""

from __future__ import annotations

import numpy as np

from rattle6d.loop.model_handoff import (
    CHECK_PERIOD_S,
    LOCKED_GATED_FRACTION,
    REJECTED_SIGMA,
    ModelHandoff,
)

STD = np.array([4.0, 0.05, 0.05, 0.3])  # m, cx, cy, Izz (named units)


class _Estimate:
    def __init__(self, named, std):
        self.named, self.named_std = np.asarray(named, float), np.asarray(std, float)


def test_the_estimate_goes_over_every_period_and_the_mass_is_checked_every_second():
    h = ModelHandoff(16.0, STD[0])
    times = np.round(np.arange(0.0, 33.0, 0.1), 6)
    due = [(float(t), why) for t in times if (why := h.due(t))]
    periods = [t for t, why in due if why == "period"]
    checks = [t for t, why in due if why == "check"]
    assert periods == [16.0, 32.0]
    assert checks[0] == CHECK_PERIOD_S
    assert set(np.round(np.diff(checks), 6)) <= {1.0, 2.0}  # a period replaces one check
    assert 16.0 not in checks and 32.0 not in checks
    assert len(checks) == 30


def test_the_model_is_rejected_by_its_mass_beyond_three_prior_std_once_the_data_know_it():
    h = ModelHandoff(16.0, STD[0])
    used = np.array([25.0, 0.0, -0.05, 0.75])
    settled = 0.1 * STD
    near, far = used.copy(), used.copy()
    near[0] += 0.99 * REJECTED_SIGMA * STD[0]
    far[0] -= 1.01 * REJECTED_SIGMA * STD[0]
    assert not h.rejects(_Estimate(near, settled), used[0])
    assert h.rejects(_Estimate(far, settled), used[0])
    # not while the prior still determines the mass better than the data
    assert not h.rejects(_Estimate(far, 1.01 * STD), used[0])
    # the CoM and the inertia settle later: far off in them is not a rejection
    assert not h.rejects(_Estimate(used + np.r_[0.0, 10 * STD[1:]], settled), used[0])
    body = _Estimate([31.4, 0, 0, 1.0], settled)
    assert h.rejects(body, 156.8)  # a model (or a global plan) made for 157 kg
    assert not h.rejects(body, 25.0)  # 1.6 prior std


def test_without_the_mass_estimated_nothing_is_checked_or_rejected():
    h = ModelHandoff(16.0, None)
    assert [h.due(t) for t in (1.0, 2.0, 16.0)] == [None, None, "period"]
    assert not h.rejects(_Estimate([31.4, 0, 0, 1.0], 0.1 * STD), 156.8)


def test_an_early_hand_off_needs_two_rejections_in_a_row_with_the_filter_locked():
    h = ModelHandoff(16.0, STD[0])
    used, settled = 25.0, 0.1 * STD
    far = _Estimate([25.0 - 1.01 * REJECTED_SIGMA * STD[0], 0, 0, 1.0], settled)
    near = _Estimate([25.0, 0, 0, 1.0], settled)
    per_check = 62  # measurements of one check period
    gated, valid = 0, 0

    def check(estimate, newly_gated=0):
        nonlocal gated, valid
        gated, valid = gated + newly_gated, valid + per_check
        return h.hands_over_early(estimate, used, gated, valid)

    assert not check(far)  # once: a transient
    assert check(far)  # twice in a row: handed over
    assert not check(far)  # the next model's checks start again
    assert not check(near) and not check(far)  # a rejection after an acceptance: one
    assert check(far)
    # with a sixth of the measurements gated the filter has lost lock: no verdict
    assert not check(far, newly_gated=10) and not check(far)
    assert check(far, newly_gated=int(LOCKED_GATED_FRACTION * per_check))
    # a regular hand-off starts the checks again
    assert not check(far) and h.due(16.0) == "period" and not check(far)
