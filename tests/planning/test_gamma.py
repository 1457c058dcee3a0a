import itertools
import math

import numpy as np
import pytest

from rattle6d.exceptions import ParameterError, SettingsError
from rattle6d.planning.gamma import (
    ConstantGamma,
    CovarianceGamma,
    ExponentialGamma,
    GammaSettings,
    StepGamma,
    build_gamma_schedule,
)


def test_constant():
    g = ConstantGamma(3.0)
    assert g(0.0) == g(1e6) == 3.0


def test_step_by_quarters():
    g = StepGamma(10.0, horizon_s=100.0)
    times = [0.0, 24.9, 25.0, 49.9, 50.0, 74.9, 75.0, 100.0, 500.0, -1.0]
    expected = [10.0, 10.0, 8.0, 8.0, 4.0, 4.0, 0.0, 0.0, 0.0, 10.0]
    assert [g(t) for t in times] == pytest.approx(expected)


def test_exponential_time_constant_is_fraction_of_horizon():
    g = ExponentialGamma(5.0, horizon_s=120.0)  # tau = 12 s (paper: 1/10)
    assert g.time_constant_s == pytest.approx(12.0)
    assert g(0.0) == pytest.approx(5.0)
    assert g(12.0) == pytest.approx(5.0 / math.e)
    assert g(36.0) == pytest.approx(5.0 * math.exp(-3))
    cut = ExponentialGamma(5.0, horizon_s=80.0, time_constant_fraction=1 / 8, cutoff=0.1)
    tau = 10.0
    assert cut(tau * math.log(10) - 1e-6) > 0.0
    assert cut(tau * math.log(10) + 1e-6) == 0.0


def test_covariance_driven_falls_and_turns_off_at_target():
    target = (0.5, math.inf, 0.01)
    g = CovarianceGamma(2.0, target)
    far = np.diag([10.0**2, 1.0, 1.0**2])
    assert g(0.0, far) == pytest.approx(2.0 * (1 - (0.01 / 1.0) ** 2))
    # least converged parameter drives: r = min(0.5/1, 0.01/0.02) = 0.5
    mid = np.diag([1.0**2, 123.0, 0.02**2])
    assert g(0.0, mid) == pytest.approx(2.0 * 0.75)
    values = [g(0.0, np.array([s**2 * 0.25, 1.0, s**2 * 1e-4])) for s in (8, 4, 2, 1.5, 1.1)]
    assert all(a > b for a, b in itertools.pairwise(values))
    at_target = np.diag([0.5**2, 99.0, 0.01**2])
    assert g(0.0, at_target) == 0.0
    assert g(0.0, at_target * 0.5) == 0.0
    # untargeted parameter never matters; broken covariance -> no excitation
    assert g(0.0, np.array([np.nan, 1.0, 1.0])) == 0.0
    with pytest.raises(ParameterError):
        g(0.0, None)


def test_bad_inputs_raise_clear_errors():
    with pytest.raises(ParameterError, match="gamma0"):
        ConstantGamma(-1.0)
    with pytest.raises(ParameterError, match="horizon_s"):
        StepGamma(1.0, 0.0)
    with pytest.raises(ParameterError, match="target_std"):
        CovarianceGamma(1.0, (math.inf,))
    with pytest.raises(SettingsError, match="kind must be one of constant, step"):
        GammaSettings(kind="linear")
    exponential = GammaSettings(kind="exponential", gamma0=1.0)
    assert isinstance(build_gamma_schedule(exponential, 50.0), ExponentialGamma)
    with pytest.raises(ParameterError, match="covariance' needs the prior std"):
        build_gamma_schedule(GammaSettings(kind="covariance"), 50.0)


def test_authors_covariance_law_and_scenario_adapter():
    g = CovarianceGamma(1.0, (0.01,), law="authors", rate=5.0, off_ratio=2.2)
    assert g(0.0, np.array([0.05**2])) == pytest.approx(math.exp(-5 * 0.2))
    assert g(0.0, np.array([0.0221**2])) > 0.0
    assert g(0.0, np.array([0.022**2])) == 0.0
    exp = build_gamma_schedule(GammaSettings(kind="exponential", gamma0=30.0), 100.0)
    assert exp(10.0) == pytest.approx(30.0 / math.e)
    assert exp(10.0 * math.log(10) + 1e-6) == 0.0  # default cutoff 0.1
    step = build_gamma_schedule(GammaSettings(kind="step", gamma0=2.0), 40.0)
    assert [step(t) for t in (0, 10, 20, 30)] == pytest.approx([2.0, 1.6, 0.8, 0.0])
    # the target is target_std_fraction (0.1) of the prior std
    cov = build_gamma_schedule(GammaSettings(kind="covariance"), 40.0, prior_std=(0.1,))
    assert cov(0.0, np.array([0.001**2])) == 0.0


def test_covariance_target_on_the_body_scale():
    settings = GammaSettings(
        kind="covariance", law="quadratic", target_std_fraction=0.01, target_scale="body"
    )
    g = build_gamma_schedule(settings, 40.0, prior_std=(5.0, 0.05), body_scale=(30.0, 0.2))
    # targets 0.3 kg and 2 mm: the mass at 0.15 kg is done, the CoM at 4 mm drives
    assert g(0.0, np.array([0.15**2, 0.004**2])) == pytest.approx(30.0 * (1 - 0.5**2))
    assert g(0.0, np.array([0.15**2, 0.0019**2])) == 0.0
    with pytest.raises(ParameterError, match="body scale"):
        build_gamma_schedule(settings, 40.0, prior_std=(5.0, 0.05))


def test_loop_turns_the_weight_off_once_the_body_targets_are_met():
    import rattle6d

    scenario = rattle6d.load_scenario(
        "granite_short",
        [
            'local_planner.gamma.kind="covariance"',
            'local_planner.gamma.law="quadratic"',
            "local_planner.gamma.target_std_fraction=0.02",
            'local_planner.gamma.target_scale="body"',
            "run.precision_fraction=0.02",
        ],
    )
    result = rattle6d.run(scenario, seed=0)
    log, s = result.run_log(), result.summary
    assert log.gamma[0] > 0
    # targets from the prior guess (run time) vs from the truth (summary): within 30 %
    t_all = s["time_to_precision_all_s"]
    assert t_all is not None
    assert np.all(log.gamma[log.t_s >= t_all * 1.3 + 1.0] == 0.0)
