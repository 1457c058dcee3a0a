import casadi as ca
import numpy as np
import pytest

from rattle6d.estimation.coordinates import ParameterCoordinates
from rattle6d.exceptions import EstimationError
from rattle6d.model.mode import NAMES_6DOF
from rattle6d.model.parameters import InertialParameters, check_physical


def test_round_trip_and_pi_map(iss_robot, granite_robot):
    for robot, names in ((iss_robot, NAMES_6DOF), (granite_robot, ("m", "cx", "cy", "Izz"))):
        c = ParameterCoordinates(robot.mode, names, robot.parameters)
        eta = c.from_parameters(robot.parameters)
        expected = (
            robot.parameters.named() if robot.mode.name == "iss" else robot.parameters.planar()
        )
        np.testing.assert_allclose(c.to_named(eta), expected, atol=1e-12)
        sym = ca.SX.sym("eta", c.size)
        pi_fn = ca.Function("pi", [sym], [c.to_pi_expr(sym)])
        pi_ref = (
            robot.parameters.dynamic_parameters()
            if robot.mode.name == "iss"
            else robot.parameters.planar_dynamic_parameters()
        )
        np.testing.assert_allclose(np.asarray(pi_fn(eta)).ravel(), pi_ref, atol=1e-12)


def test_every_coordinate_vector_is_a_real_body(iss_robot):
    c = ParameterCoordinates("iss", NAMES_6DOF, iss_robot.parameters)
    rng = np.random.default_rng(0)
    eta0 = c.from_parameters(iss_robot.parameters)
    for _ in range(200):
        eta = eta0 + rng.normal(scale=2.0, size=10)
        named = c.to_named(eta)
        body = InertialParameters.from_named(named)  # raises if non-physical
        check_physical(body.mass_kg, body.inertia_com_kgm2, "sample")


def test_subset_keeps_the_rest_at_the_reference(iss_robot):
    c = ParameterCoordinates("iss", ("m", "Ixx", "Iyy", "Izz"), iss_robot.parameters)
    assert c.size == 4 and c.names == ("m", "Ixx", "Iyy", "Izz")
    eta = c.from_parameters(iss_robot.parameters) + np.array([0.1, 0.2, -0.1, 0.05])
    named = c.to_named(eta)
    np.testing.assert_allclose(named[1:4], iss_robot.parameters.com_body_m, atol=1e-15)
    assert named[0] == pytest.approx(iss_robot.parameters.mass_kg * np.exp(0.1))


def test_bad_subsets_are_refused(iss_robot, granite_robot):
    with pytest.raises(EstimationError, match="by groups"):
        ParameterCoordinates("iss", ("m", "Izz"), iss_robot.parameters)
    with pytest.raises(EstimationError, match="allowed"):
        ParameterCoordinates("granite", ("m", "Ixx"), granite_robot.parameters)
    with pytest.raises(EstimationError, match="empty"):
        ParameterCoordinates("granite", (), granite_robot.parameters)
