import numpy as np
import pytest

from rattle6d.dynamics import FreeFlyerDynamics
from rattle6d.estimation.coordinates import ParameterCoordinates
from rattle6d.estimation.twist_model import TwistModel
from rattle6d.model.mode import NAMES_3DOF, NAMES_6DOF


@pytest.mark.parametrize("robot_name", ["granite_robot", "iss_robot"])
def test_twist_step_equals_free_flyer_dynamics(robot_name, request):
    robot = request.getfixturevalue(robot_name)
    mode = robot.mode.name
    names = NAMES_6DOF if mode == "iss" else NAMES_3DOF
    c = ParameterCoordinates(mode, names, robot.parameters)
    tm = TwistModel(c)
    ff = FreeFlyerDynamics(mode, "pi")
    rng = np.random.default_rng(1)
    eta = c.from_parameters(robot.parameters)
    pi_ = robot.parameters.expressed("pi", planar=mode == "granite")
    for _ in range(5):
        v = rng.normal(scale=0.2, size=tm.nv)
        u = rng.normal(scale=0.2, size=tm.nu)
        x = np.r_[np.zeros(3), 0, 0, 0, 1, v] if mode == "iss" else np.r_[0, 0, 0, v]
        x_next = ff.step_numeric(x, u, pi_, 0.05)
        np.testing.assert_allclose(tm.step(v, u, eta, 0.05), x_next[-tm.nv :], atol=1e-13)


def test_jacobians_match_finite_differences(iss_robot):
    c = ParameterCoordinates("iss", NAMES_6DOF, iss_robot.parameters)
    tm = TwistModel(c)
    rng = np.random.default_rng(2)
    v, u = rng.normal(scale=0.2, size=6), rng.normal(scale=0.2, size=6)
    eta = c.from_parameters(iss_robot.parameters)
    _, a, b, g = tm.jacobians(v, u, eta, 0.1)
    h = 1e-6
    for mat, arg in ((a, 0), (b, 1), (g, 2)):
        base = [v, u, eta]
        for j in range(mat.shape[1]):
            plus = [x.copy() for x in base]
            minus = [x.copy() for x in base]
            plus[arg][j] += h
            minus[arg][j] -= h
            fd = (tm.step(*plus, 0.1) - tm.step(*minus, 0.1)) / (2 * h)
            np.testing.assert_allclose(mat[:, j], fd, atol=1e-7)
