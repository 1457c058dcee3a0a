import numpy as np
import pinocchio as pin
import pytest

from rattle6d.exceptions import ParameterError
from rattle6d.model.parameters import (
    InertialParameters,
    check_physical,
    named_to_pi,
    pi_to_named,
)


def random_body(rng):
    """A random physical body (pin.Inertia.Random can violate the triangle inequality)."""
    return InertialParameters.from_log_cholesky(rng.normal(scale=0.5, size=10))


def test_pi_matches_pinocchio_and_round_trips():
    rng = np.random.default_rng(1)
    for _ in range(50):
        inertia = random_body(rng).to_pin_inertia()
        body = InertialParameters.from_pin_inertia(inertia)
        np.testing.assert_allclose(
            body.dynamic_parameters(), inertia.toDynamicParameters(), atol=1e-12
        )
        back = InertialParameters.from_dynamic_parameters(body.dynamic_parameters())
        np.testing.assert_allclose(back.named(), body.named(), atol=1e-12)
        np.testing.assert_allclose(named_to_pi(body.named()), body.dynamic_parameters(), atol=1e-12)
        np.testing.assert_allclose(pi_to_named(body.dynamic_parameters()), body.named(), atol=1e-12)
        np.testing.assert_allclose(
            named_to_pi(body.planar()), body.planar_dynamic_parameters(), atol=1e-12
        )


def test_log_cholesky_matches_pinocchio_and_round_trips():
    rng = np.random.default_rng(2)
    for _ in range(50):
        eta = rng.normal(scale=0.5, size=10)
        expected = pin.LogCholeskyParameters(eta).toDynamicParameters()
        body = InertialParameters.from_log_cholesky(eta)
        np.testing.assert_allclose(body.dynamic_parameters(), expected, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(body.log_cholesky(), eta, atol=1e-9)


def test_every_log_cholesky_vector_is_physical():
    rng = np.random.default_rng(3)
    for _ in range(200):
        body = InertialParameters.from_log_cholesky(rng.normal(scale=2.0, size=10))
        eig = np.linalg.eigvalsh(body.inertia_com_kgm2)
        assert body.mass_kg > 0 and eig[0] > 0 and eig[0] + eig[1] >= eig[2] * (1 - 1e-9)


def test_composite_of_two_bodies_is_parallel_axis():
    a = InertialParameters(2.0, [0.1, 0, 0], np.diag([0.01, 0.02, 0.02]))
    b = InertialParameters(1.0, [-0.2, 0, 0], np.diag([0.01, 0.01, 0.01]))
    c = a.combined(b)
    assert c.mass_kg == pytest.approx(3.0)
    np.testing.assert_allclose(c.com_body_m, [0.0, 0, 0], atol=1e-15)
    # Izz about the common CoM: 0.02 + 0.01 + 2 * 0.1^2 + 1 * 0.2^2 = 0.09
    assert c.inertia_com_kgm2[2, 2] == pytest.approx(0.09)


@pytest.mark.parametrize(
    ("mass", "inertia", "message"),
    [
        (0.0, np.eye(3), "mass must be > 0 kg, got 0"),
        (-1.0, np.eye(3), "mass must be > 0 kg, got -1"),
        (1.0, np.diag([1.0, 1.0, -0.1]), "positive definite"),
        (1.0, np.diag([0.1, 0.1, 0.5]), "triangle inequality"),
        (1.0, np.array([[1, 0.5, 0], [0, 1, 0], [0, 0, 1.0]]), "symmetric"),
        (float("nan"), np.eye(3), "finite"),
    ],
)
def test_non_physical_bodies_are_refused(mass, inertia, message):
    with pytest.raises(ParameterError, match=message):
        check_physical(mass, inertia, where="test body")
    with pytest.raises(ParameterError, match=message):
        InertialParameters(mass, [0, 0, 0], inertia)


def test_wrong_vector_sizes_are_refused():
    with pytest.raises(ParameterError, match="must have 10 entries, got 3"):
        InertialParameters.from_dynamic_parameters([1, 2, 3])
    with pytest.raises(ParameterError, match="4 or 10 entries"):
        named_to_pi([1.0, 2.0])
