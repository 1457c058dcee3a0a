"""Failure paths: every bad step returns the fallback with its status, never raises."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from nmpc_helpers import LIMITS, SHORT, rest_state

from rattle6d.control import (
    ControlStatus,
    RtiController,
    braking_input,
    shift_sequence,
)
from rattle6d.control.converged import IpoptController
from rattle6d.exceptions import ControlInputError

THETA = {
    "iss": np.array([15.27, 0.01, -0.02, 0.0, 0.3, 0.3, 0.3, 0, 0, 0]),
    "granite": np.array([31.4, 0.0, -0.115, 0.98]),
}


def _moving(mode):
    x = rest_state(mode)
    if mode == "iss":
        x[7:13] = [0.05, -0.001, 0.0, 0.0, 0.01, -0.3]
    else:
        x[3:6] = [0.05, -0.001, -0.3]
    return x


def _reference(mode, n):
    return np.tile(rest_state(mode), (n + 1, 1)), np.zeros((n, 3 if mode == "granite" else 6))


def _controller(mode, dynamics, models, **changes):
    return RtiController(
        dynamics[mode], dataclasses.replace(SHORT, **changes), LIMITS, models[mode]
    )


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_braking_law_opposes_velocity_within_limits(mode):
    u_max = (
        np.r_[0.35, 0.35, 0.35, 0.035, 0.035, 0.035] if mode == "iss" else np.r_[0.35, 0.35, 0.035]
    )
    u = braking_input(mode, _moving(mode), u_max, 0.02, 0.02)
    if mode == "iss":
        np.testing.assert_allclose(u, [-0.35, 0.35 * 0.05, 0, 0, -0.035 * 0.5, 0.035])
    else:
        np.testing.assert_allclose(u, [-0.35, 0.35 * 0.05, 0.035])
    assert np.all(np.abs(u) <= u_max)
    np.testing.assert_array_equal(
        braking_input(mode, np.full(_moving(mode).shape, np.nan), u_max, 0.02, 0.02), 0
    )


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_nan_parameter_first_step_brakes(mode, dynamics, tracking_models):
    ctl = _controller(mode, dynamics, tracking_models)
    x_ref, u_ref = _reference(mode, ctl.n)
    theta = THETA[mode].copy()
    theta[0] = np.nan
    step = ctl.step(_moving(mode), x_ref, u_ref, theta)
    assert step.status is ControlStatus.NON_FINITE_INPUT and step.fallback == "braking"
    expected = braking_input(
        mode, _moving(mode), ctl.u_max, SHORT.braking_speed_mps, SHORT.braking_rate_radps
    )
    np.testing.assert_allclose(step.u_body, expected)
    assert ctl.stats.fallbacks == 1 and ctl.stats.by_status["non_finite_input"] == 1


def test_fallback_shifts_previous_inputs_then_brakes(dynamics, tracking_models):
    ctl = _controller("iss", dynamics, tracking_models, max_shifted_fallback_steps=2)
    x_ref, u_ref = _reference("iss", ctl.n)
    x = _moving("iss")
    good = ctl.step(x, x_ref, u_ref, THETA["iss"])
    assert good.ok and good.fallback is None
    bad = THETA["iss"].copy()
    bad[4] = np.inf
    first = ctl.step(x, x_ref, u_ref, bad)
    second = ctl.step(x, x_ref, u_ref, bad)
    third = ctl.step(x, x_ref, u_ref, bad)
    assert [s.fallback for s in (first, second, third)] == ["shifted", "shifted", "braking"]
    np.testing.assert_array_equal(first.u_sequence, shift_sequence(good.u_sequence))
    np.testing.assert_array_equal(second.u_body, good.u_sequence[2])
    assert ctl.stats.steps == 4 and ctl.stats.fallbacks == 3
    recovered = ctl.step(x, x_ref, u_ref, THETA["iss"])
    assert recovered.ok


@pytest.mark.parametrize(
    ("mode", "theta"),
    [
        ("iss", np.array([-15.0, 0, 0, 0, 0.3, 0.3, 0.3, 0, 0, 0])),  # negative mass
        ("iss", np.array([15.0, 0, 0, 0, 0.1, 0.1, 0.5, 0, 0, 0])),  # triangle inequality
        ("granite", np.array([31.4, 0.0, -0.1, -0.5])),  # negative Izz
    ],
)
def test_non_physical_parameters_fall_back(mode, theta, dynamics, tracking_models):
    ctl = _controller(mode, dynamics, tracking_models)
    x_ref, u_ref = _reference(mode, ctl.n)
    step = ctl.step(_moving(mode), x_ref, u_ref, theta)
    assert step.status is ControlStatus.INVALID_PARAMETERS and step.fallback == "braking"


@pytest.mark.parametrize("bad", ["nan_state", "zero_quaternion", "nan_reference"])
def test_bad_state_or_reference_falls_back(bad, dynamics, tracking_models):
    ctl = _controller("iss", dynamics, tracking_models)
    x_ref, u_ref = _reference("iss", ctl.n)
    x = _moving("iss")
    if bad == "nan_state":
        x[0] = np.nan
    elif bad == "zero_quaternion":
        x[3:7] = 0.0
    else:
        x_ref[3, 2] = np.nan
    step = ctl.step(x, x_ref, u_ref, THETA["iss"])
    assert step.status is ControlStatus.NON_FINITE_INPUT and step.fallback == "braking"
    assert np.all(np.isfinite(step.u_body)) and np.all(np.abs(step.u_body) <= ctl.u_max)


def test_overflowing_model_gives_non_finite_output(dynamics, tracking_models):
    ctl = _controller("iss", dynamics, tracking_models)
    x_ref, u_ref = _reference("iss", ctl.n)
    tiny = np.array([1e-300, 0, 0, 0, 1e-300, 1e-300, 1e-300, 0, 0, 0])  # physical, absurd
    step = ctl.step(_moving("iss"), x_ref, u_ref, tiny)
    assert step.status is ControlStatus.NON_FINITE_OUTPUT and step.fallback == "braking"


def test_qp_iteration_cap_gives_solver_failed(dynamics, tracking_models):
    ctl = _controller("iss", dynamics, tracking_models, max_qp_iterations=1, qp_eps_abs=1e-14)
    x_ref, u_ref = _reference("iss", ctl.n)
    step = ctl.step(_moving("iss"), x_ref, u_ref, THETA["iss"])
    assert step.status is ControlStatus.SOLVER_FAILED and step.fallback == "braking"
    assert step.qp_iterations >= 1


def test_late_step_is_discarded(dynamics, tracking_models):
    ctl = _controller("granite", dynamics, tracking_models, time_budget_s=1e-9)
    x_ref, u_ref = _reference("granite", ctl.n)
    step = ctl.step(_moving("granite"), x_ref, u_ref, THETA["granite"])
    assert step.status is ControlStatus.LATE and step.fallback == "braking"
    assert ctl.stats.by_status == {"late": 1}


def test_ipopt_failure_falls_back(dynamics, tracking_models):
    ctl = IpoptController(
        dynamics["granite"], SHORT, LIMITS, tracking_models["granite"], max_iter=1
    )
    x_ref, u_ref = _reference("granite", ctl.n)
    x_ref[:, 0] = 0.3
    step = ctl.step(_moving("granite"), x_ref, u_ref, THETA["granite"])
    assert step.status is ControlStatus.SOLVER_FAILED and step.fallback == "braking"
    nan_theta = np.full(4, np.nan)
    assert ctl.step(_moving("granite"), x_ref, u_ref, nan_theta).status is (
        ControlStatus.NON_FINITE_INPUT
    )


def test_wrong_shapes_raise_one_clear_error(dynamics, tracking_models):
    ctl = _controller("granite", dynamics, tracking_models)
    x_ref, u_ref = _reference("granite", ctl.n)
    with pytest.raises(ControlInputError, match=r"x_ref must have shape \(9, 6\)"):
        ctl.step(_moving("granite"), x_ref[:-1], u_ref, THETA["granite"])
    with pytest.raises(ControlInputError, match="theta must have shape"):
        ctl.step(_moving("granite"), x_ref, u_ref, np.ones(10))


class _InfeasibleSolver:
    """Stands in for the nlpsol: reports local infeasibility, as ipopt would."""

    def __call__(self, **kwargs):
        return {"x": np.zeros(1), "lam_g": np.zeros(1), "lam_x": np.zeros(1)}

    def stats(self):
        return {"success": False, "return_status": "Infeasible_Problem_Detected", "iter_count": 7}


def test_infeasible_report_falls_back_with_its_status(dynamics, tracking_models):
    # The tracking QP has only an input box around a feasible guess, so it cannot be
    # infeasible; the status path is exercised through the baseline's solver report.
    ctl = IpoptController(dynamics["granite"], SHORT, LIMITS, tracking_models["granite"])
    x_ref, u_ref = _reference("granite", ctl.n)
    good = ctl.step(_moving("granite"), x_ref, u_ref, THETA["granite"])
    ctl.solver = _InfeasibleSolver()
    step = ctl.step(_moving("granite"), x_ref, u_ref, THETA["granite"])
    assert step.status is ControlStatus.INFEASIBLE and step.fallback == "shifted"
    assert step.qp_iterations == 7
    np.testing.assert_array_equal(step.u_body, good.u_sequence[1])


def test_solver_exception_becomes_a_fallback(dynamics, tracking_models):
    ctl = _controller("granite", dynamics, tracking_models)
    x_ref, u_ref = _reference("granite", ctl.n)

    def broken(*args):
        raise TypeError("boom")

    ctl._solve = broken
    step = ctl.step(_moving("granite"), x_ref, u_ref, THETA["granite"])
    assert step.status is ControlStatus.SOLVER_FAILED and step.fallback == "braking"
    assert ctl.last_error == "TypeError: boom"
