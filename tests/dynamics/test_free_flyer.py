"""CasADi dynamics == Pinocchio (aba, rnea, bodyRegressor), and Jacobians == FD."""

import numpy as np
import pinocchio as pin
import pytest

from rattle6d.dynamics import FreeFlyerDynamics, state_from_pin, state_to_pin
from rattle6d.model.parameters import InertialParameters
from rattle6d.model.robot import rigid_body_model

N_SAMPLES = 300


@pytest.fixture(scope="module")
def dyn6():
    return FreeFlyerDynamics("iss", "pi")


@pytest.fixture(scope="module")
def dyn3():
    return FreeFlyerDynamics("granite", "named")


def random_body(rng):
    return InertialParameters.from_log_cholesky(rng.normal(scale=0.7, size=10))


def random_state(mode, rng):
    if mode == "iss":
        q = rng.normal(size=4)
        return np.r_[rng.normal(size=3), q / np.linalg.norm(q), rng.normal(size=6)]
    return np.r_[rng.normal(size=2), rng.uniform(-np.pi, np.pi), rng.normal(size=3)]


def rel_err(a, b):
    return np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))


def test_forward_dynamics_equals_pin_aba_6dof(dyn6):
    rng = np.random.default_rng(10)
    worst = 0.0
    for _ in range(N_SAMPLES):
        body = random_body(rng)
        model = rigid_body_model("iss", body)
        data = model.createData()
        x, u = random_state("iss", rng), rng.normal(size=6)
        q, v = state_to_pin("iss", x)
        a_pin = pin.aba(model, data, q, v, u)
        xdot = np.asarray(dyn6.f(x, u, body.dynamic_parameters())).ravel()
        worst = max(worst, rel_err(xdot[7:], a_pin))
        # kinematics: p_dot = R v, quaternion rate consistent with pin.integrate
        dt = 1e-7
        q_next = pin.integrate(model, q, v * dt)
        np.testing.assert_allclose(xdot[:7], (q_next - q) / dt, atol=2e-6)
    assert worst <= 1e-9


def test_forward_dynamics_equals_pin_aba_3dof(dyn3):
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(N_SAMPLES):
        body = random_body(rng)
        model = rigid_body_model("granite", body)
        data = model.createData()
        x, u = random_state("granite", rng), rng.normal(size=3)
        q, v = state_to_pin("granite", x)
        a_pin = pin.aba(model, data, q, v, u)
        xdot = np.asarray(dyn3.f(x, u, body.planar())).ravel()
        worst = max(worst, rel_err(xdot[3:], a_pin))
        dt = 1e-7
        x_next = state_from_pin("granite", pin.integrate(model, q, v * dt), v)
        np.testing.assert_allclose(xdot[:3], (x_next[:3] - x[:3]) / dt, atol=2e-6)
    assert worst <= 1e-9


def test_parametrisations_agree(dyn6):
    rng = np.random.default_rng(12)
    named = FreeFlyerDynamics("iss", "named")
    logchol = FreeFlyerDynamics("iss", "log_cholesky")
    for _ in range(50):
        body = random_body(rng)
        x, u = random_state("iss", rng), rng.normal(size=6)
        ref = np.asarray(dyn6.f(x, u, body.dynamic_parameters())).ravel()
        for dyn, theta in ((named, body.named()), (logchol, body.log_cholesky())):
            assert rel_err(np.asarray(dyn.f(x, u, theta)).ravel(), ref) <= 1e-9


def test_inverse_dynamics_and_regressor_equal_pinocchio(dyn6):
    rng = np.random.default_rng(13)
    for _ in range(N_SAMPLES):
        body = random_body(rng)
        model = rigid_body_model("iss", body)
        data = model.createData()
        x = random_state("iss", rng)
        q, v = state_to_pin("iss", x)
        a = rng.normal(size=6)
        tau = pin.rnea(model, data, q, v, a)
        pi_ = body.dynamic_parameters()
        assert rel_err(np.asarray(dyn6.inverse_dynamics(v, a, pi_)).ravel(), tau) <= 1e-9
        y_pin = pin.bodyRegressor(pin.Motion(v), pin.Motion(a))
        y = np.asarray(dyn6.regressor(v, a))
        assert rel_err(y, y_pin) <= 1e-12
        assert rel_err(y @ pi_, tau) <= 1e-9


def test_three_dof_equals_paper_equations(dyn3):
    """The paper's 3-DOF equations (Sec. II-A) with the classical acceleration."""
    rng = np.random.default_rng(14)
    for _ in range(N_SAMPLES):
        m, cx, cy, izz = rng.uniform(1, 40), *rng.normal(scale=0.2, size=2), rng.uniform(0.05, 2)
        vx, vy, wz, ax, ay, alpha = rng.normal(size=6)
        acc_x, acc_y = ax - wz * vy, ay + wz * vx  # inertial acceleration of CM0, body axes
        fx = m * (acc_x - alpha * cy - wz**2 * cx)
        fy = m * (acc_y + alpha * cx - wz**2 * cy)
        tz = m * cx * acc_y - m * cy * acc_x + (izz + m * (cx**2 + cy**2)) * alpha
        wrench = np.asarray(
            dyn3.inverse_dynamics([vx, vy, wz], [ax, ay, alpha], [m, cx, cy, izz])
        ).ravel()
        assert rel_err(wrench, np.array([fx, fy, tz])) <= 1e-9
        # forward dynamics inverts it
        xdot = np.asarray(dyn3.f([0, 0, 0.3, vx, vy, wz], [fx, fy, tz], [m, cx, cy, izz])).ravel()
        assert rel_err(xdot[3:], np.array([ax, ay, alpha])) <= 1e-9


def test_three_dof_is_the_six_dof_model_restricted_to_the_plane(dyn6):
    rng = np.random.default_rng(15)
    dyn3_pi = FreeFlyerDynamics("granite", "pi")
    for _ in range(N_SAMPLES):
        body = random_body(rng)
        vx, vy, wz, ax, ay, alpha = rng.normal(size=6)
        w6 = np.asarray(
            dyn6.inverse_dynamics(
                [vx, vy, 0, 0, 0, wz], [ax, ay, 0, 0, 0, alpha], body.dynamic_parameters()
            )
        ).ravel()
        w3 = np.asarray(
            dyn3_pi.inverse_dynamics(
                [vx, vy, wz], [ax, ay, alpha], body.planar_dynamic_parameters()
            )
        ).ravel()
        assert rel_err(w3, w6[[0, 1, 5]]) <= 1e-9
        y6 = np.asarray(dyn6.regressor([vx, vy, 0, 0, 0, wz], [ax, ay, 0, 0, 0, alpha]))
        y3 = np.asarray(dyn3_pi.regressor([vx, vy, wz], [ax, ay, alpha]))
        np.testing.assert_allclose(y3, y6[np.ix_([0, 1, 5], [0, 1, 2, 9])], atol=1e-12)
        # the planar rows ignore the out-of-plane parameters
        assert np.allclose(np.delete(y6[[0, 1, 5]], [0, 1, 2, 9], axis=1), 0.0)


def test_arm_held_still_full_model_matches_composite(iss_robot, granite_robot, dyn6, dyn3):
    """Full multibody model, arm joints held at the grasp pose: root acceleration solves
    the root block of M(q) a = tau - nle, which must equal the composite body's f."""
    rng = np.random.default_rng(16)
    for robot, dyn in ((iss_robot, dyn6), (granite_robot, dyn3)):
        model = robot.full_model
        data = model.createData()
        assert robot.frame_id("cm0") > 0
        nr = 6 if robot.mode.name == "iss" else 3
        theta = robot.parameters.expressed(dyn.parametrisation, planar=robot.mode.name == "granite")
        for _ in range(60):
            x = random_state(robot.mode.name, rng) * 0.5
            u = rng.normal(size=nr)
            # state of CM0 -> configuration and velocity of the root (body link)
            q_cm0, v_cm0 = state_to_pin(robot.mode, x)
            cm0_in_base = robot.placement_cm0_in_base
            if robot.mode.name == "iss":
                o_m_cm0 = pin.XYZQUATToSE3(q_cm0)
                o_m_base = o_m_cm0 * cm0_in_base.inverse()
                q_root = pin.SE3ToXYZQUAT(o_m_base)
                v_root = cm0_in_base.act(pin.Motion(v_cm0)).vector
                f_root = cm0_in_base.act(pin.Force(u)).vector
            else:
                # planar: CM0 offset in z does not change in-plane kinematics
                c, s = q_cm0[2], q_cm0[3]
                off = cm0_in_base.translation[:2]
                q_root = np.r_[q_cm0[:2] - np.array([[c, -s], [s, c]]) @ off, c, s]
                v6 = cm0_in_base.act(pin.Motion(np.r_[v_cm0[:2], 0, 0, 0, v_cm0[2]])).vector
                v_root = v6[[0, 1, 5]]
                f6 = cm0_in_base.act(pin.Force(np.r_[u[:2], 0, 0, 0, u[2]])).vector
                f_root = f6[[0, 1, 5]]
            q = robot.q_grasp.copy()
            q[: len(q_root)] = q_root
            v = np.zeros(model.nv)
            v[:nr] = v_root
            mass = pin.crba(model, data, q)
            mass = np.triu(mass) + np.triu(mass, 1).T
            nle = pin.nonLinearEffects(model, data, q, v)
            a_root = np.linalg.solve(mass[:nr, :nr], f_root - nle[:nr])
            # back to the CM0 frame: a_cm0 = X^-1 a_root (constant offset, v x X terms vanish
            # for a rigid offset expressed as a spatial motion transform)
            if robot.mode.name == "iss":
                a_cm0 = cm0_in_base.actInv(pin.Motion(a_root)).vector
            else:
                a6 = cm0_in_base.actInv(pin.Motion(np.r_[a_root[:2], 0, 0, 0, a_root[2]])).vector
                a_cm0 = a6[[0, 1, 5]]
            xdot = np.asarray(dyn.f(x, u, theta)).ravel()
            assert rel_err(xdot[-nr:], a_cm0) <= 1e-9


def fd_jacobian(fun, x0, eps=1e-6):
    cols = []
    for i in range(len(x0)):
        e = np.zeros(len(x0))
        e[i] = eps
        cols.append((fun(x0 + e) - fun(x0 - e)) / (2 * eps))
    return np.stack(cols, axis=1)


@pytest.mark.parametrize("mode", ["iss", "granite"])
def test_step_jacobians_equal_finite_differences_on_the_manifold(mode, dyn6, dyn3):
    rng = np.random.default_rng(17)
    dyn = dyn6 if mode == "iss" else dyn3
    dt = 0.3
    for _ in range(10):
        body = random_body(rng)
        theta = body.expressed(dyn.parametrisation, planar=mode == "granite")
        x, u = random_state(mode, rng) * 0.5, rng.normal(size=dyn.nu)
        if mode == "iss":
            x[3:7] /= np.linalg.norm(x[3:7])
        check_jacobians_at(dyn, mode, body, theta, x, u, dt)


def check_jacobians_at(dyn, mode, body, theta, x, u, dt):
    a_emb, b, g = (np.asarray(m) for m in dyn.step_jacobians(x, u, theta, dt))

    def step(xx, uu=u, th=theta):
        return dyn.step_numeric(xx, uu, th, dt)

    np.testing.assert_allclose(b, fd_jacobian(lambda uu: step(x, uu), u), atol=1e-6)
    np.testing.assert_allclose(g, fd_jacobian(lambda th: step(x, u, th), theta), atol=1e-6)
    # embedding Jacobian along manifold directions generated by pin.integrate
    model = rigid_body_model(mode, body)
    q, v = state_to_pin(mode, x)

    def on_manifold(dq, q=q, v=v, model=model):
        return state_from_pin(mode, pin.integrate(model, q, dq[: model.nv]), v + dq[model.nv :])

    jac_int = fd_jacobian(on_manifold, np.zeros(2 * model.nv))
    lhs = fd_jacobian(lambda d: step(on_manifold(d)), np.zeros(2 * model.nv))
    np.testing.assert_allclose(a_emb @ jac_int, lhs, atol=1e-5)
    # tangent Jacobians against FD with the model's own (+) / (-)
    a_t, b_t, g_t = (np.asarray(m) for m in dyn.step_tangent_jacobians(x, u, theta, dt))
    x_next = step(x)
    np.testing.assert_allclose(
        a_t,
        fd_jacobian(lambda d: dyn.difference(x_next, step(dyn.integrate(x, d))), np.zeros(dyn.ndx)),
        atol=1e-6,
    )
    np.testing.assert_allclose(
        g_t, fd_jacobian(lambda th: dyn.difference(x_next, step(x, u, th)), theta), atol=1e-6
    )
    np.testing.assert_allclose(
        b_t, fd_jacobian(lambda uu: dyn.difference(x_next, step(x, uu)), u), atol=1e-6
    )


def test_rk4_step_converges_to_pinocchio_integration(dyn6):
    """The discrete step is a 4th-order integrator of the same ODE (fine pin.aba reference)."""
    rng = np.random.default_rng(18)
    body = random_body(rng)
    model = rigid_body_model("iss", body)
    data = model.createData()
    x0, u = random_state("iss", rng) * 0.3, rng.normal(size=6) * 0.2
    x0[3:7] /= np.linalg.norm(x0[3:7])
    q, v = state_to_pin("iss", x0)
    h = 1e-4
    for _ in range(round(0.3 / h)):
        # explicit midpoint on the Lie group: second order, fine enough as the reference
        a1 = pin.aba(model, data, q, v, u)
        vm = v + 0.5 * h * a1
        qm = pin.integrate(model, q, 0.5 * h * v)
        a2 = pin.aba(model, data, qm, vm, u)
        q = pin.integrate(model, q, h * vm)
        v = v + h * a2
    x_ref = np.r_[q, v]

    def rk4_error(n_sub):
        x = x0.copy()
        for _ in range(n_sub):
            x = dyn6.step_numeric(x, u, body.dynamic_parameters(), 0.3 / n_sub)
        assert abs(np.linalg.norm(x[3:7]) - 1.0) < 1e-14
        ref = x_ref.copy()
        if np.dot(ref[3:7], x[3:7]) < 0:
            ref[3:7] *= -1
        return np.max(np.abs(x - ref))

    e1, e2, e4 = rk4_error(1), rk4_error(2), rk4_error(4)
    assert e1 / e2 > 8 and e2 / e4 > 8  # fourth order: ~16x per halving
    assert e4 < 1e-7
