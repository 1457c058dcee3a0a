import casadi as ca
import numpy as np
import pytest

from rattle6d.exceptions import ParameterError
from rattle6d.planning.information import (
    build_criterion_function,
    criterion_expr,
    criterion_value,
    inverse_expr,
    weighted_crlb,
)


def _spd(n, seed, cond=1e3):
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    eig = np.logspace(0, np.log10(cond), n)
    return q @ np.diag(eig) @ q.T


@pytest.mark.parametrize("n", [4, 10])
def test_safe_inverse_matches_numpy_on_spd(n):
    m = _spd(n, 1)
    sym = ca.SX.sym("m", n, n)
    f = ca.Function("inv", [sym], [inverse_expr(sym, 1e-9)])
    np.testing.assert_allclose(np.array(f(m)), np.linalg.inv(m), rtol=1e-8, atol=1e-12)


def test_criteria_analytic_on_diagonal():
    m = np.diag([4.0, 1.0, 0.25, 100.0])
    w = np.array([1.0, 2.0, 0.0, 1.0])
    # A: sum w_i / m_i; D: log prod over w>0 of w_i/m_i; E: max w_i/m_i
    assert criterion_value(m, w, "A") == pytest.approx(0.25 + 2.0 + 0.01)
    assert criterion_value(m, w, "D") == pytest.approx(np.log(0.25 * 2.0 * 0.01))
    assert criterion_value(m, w, "E") == pytest.approx(2.0)
    f = {c: build_criterion_function(4, c) for c in "ADE"}
    floor = np.full(4, 1e-9)
    assert float(f["A"](m, w, floor)[0]) == pytest.approx(2.26, rel=1e-9)
    assert float(f["D"](m, w, floor)[0]) == pytest.approx(np.log(0.005), rel=1e-9)
    # Schatten-8 upper bound of lambda_max: (2^8 + 0.25^8 + 0.01^8)^(1/8)
    assert float(f["E"](m, w, floor)[0]) == pytest.approx(2.0, rel=1e-6)
    assert float(f["E"](m, w, floor)[0]) >= 2.0


@pytest.mark.parametrize("criterion", ["A", "D", "E"])
def test_symbolic_matches_numeric_and_gradient_matches_fd(criterion):
    n = 10
    rng = np.random.default_rng(3)
    m = _spd(n, 2, cond=1e2)
    w = rng.uniform(0.2, 2.0, n)
    f = build_criterion_function(n, criterion)
    floor = np.full(n, 1e-9)
    phi_dm, grad_dm = f(m, w, floor)
    phi, grad = float(phi_dm), np.array(grad_dm)
    ref = criterion_value(m, w, criterion)
    # E is the Schatten-8 bound: within a factor n^(1/8) above lambda_max
    if criterion == "E":
        assert ref <= float(phi) <= ref * n ** (1 / 8)
    else:
        assert float(phi) == pytest.approx(ref, rel=1e-9)
    # directional derivative along a symmetric perturbation
    dm = rng.normal(size=(n, n))
    dm = dm + dm.T
    h = 1e-6
    fd = (float(f(m + h * dm, w, floor)[0]) - float(f(m - h * dm, w, floor)[0])) / (2 * h)
    assert np.sum(grad * dm) == pytest.approx(fd, rel=1e-5)
    # the criterion decreases with more information: gradient is NSD
    assert np.max(np.linalg.eigvalsh(grad)) <= 1e-10


def test_weights_focus_on_parameters():
    m = _spd(4, 4)
    only_izz = np.array([0.0, 0.0, 0.0, 1.0])
    assert criterion_value(m, only_izz, "A") == pytest.approx(np.linalg.inv(m)[3, 3])
    assert criterion_value(m, only_izz, "D") == pytest.approx(np.log(np.linalg.inv(m)[3, 3]))
    sym = ca.SX.sym("m", 4, 4)
    fd = ca.Function("d", [sym], [criterion_expr(sym, ca.DM(only_izz), "D")])
    assert float(fd(m)) == pytest.approx(np.log(np.linalg.inv(m)[3, 3]), rel=1e-9)


@pytest.mark.parametrize("criterion", ["A", "D", "E"])
def test_indefinite_information_stays_finite(criterion):
    n = 4
    f = build_criterion_function(n, criterion)
    floor = np.full(n, 1e-3)
    for m in (_spd(n, 5) - 50 * np.eye(n), np.zeros((n, n)), -np.eye(n)):
        phi, grad = f(m, np.ones(n), floor)
        assert np.isfinite(float(phi))
        assert np.all(np.isfinite(np.array(grad)))


def test_numeric_rejects_non_pd_and_bad_weights():
    with pytest.raises(ParameterError, match="positive definite"):
        weighted_crlb(-np.eye(3))
    with pytest.raises(ParameterError, match="weights"):
        criterion_value(np.eye(3), [1.0, -1.0, 1.0])
    with pytest.raises(ParameterError, match="allowed"):
        criterion_value(np.eye(3), None, "T")
