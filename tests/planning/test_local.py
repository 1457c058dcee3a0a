"""Information-aware local planner: information gain, feasibility through Pinocchio, fallbacks."""

import numpy as np
import pinocchio as pin
import pytest

from rattle6d.dynamics.free_flyer import FreeFlyerDynamics
from rattle6d.estimation.coordinates import ParameterCoordinates
from rattle6d.estimation.fisher import FisherModel, fisher_information
from rattle6d.model.limits import Limits
from rattle6d.model.parameters import InertialParameters
from rattle6d.model.robot import rigid_body_model
from rattle6d.planning.information import criterion_value
from rattle6d.planning.local.constraints import BoxKeepIn, sphere_keep_out
from rattle6d.planning.local.planner import (
    INFORMATIVE_BUDGET_SHARE,
    WARM_CAPPED_ATTEMPTS,
    LocalPlanner,
)
from rattle6d.planning.local.settings import LocalPlannerSettings

TWIST_STD = (0.002, 0.002)
#: The paper's granite input bound (|u| <= 0.4 N) and a tenth of it in torque.
LIMITS = Limits(force_body_N=(0.4, 0.4, 0.4), torque_body_Nm=(0.04, 0.04, 0.04))


def make_planner(mode, constraints=(), parameter_map=None, **settings):
    """A planner built from LocalPlannerSettings (defaults as the loop runs them)."""
    return LocalPlanner(
        LocalPlannerSettings(**settings), mode, LIMITS, TWIST_STD, constraints, parameter_map
    )


GRANITE_BODY = InertialParameters(31.368, [0.0, -0.1147, 0.0], np.diag([0.9, 0.9, 0.9818]))
ISS_BODY = InertialParameters(
    15.27, [0.01, -0.02, 0.03], [[0.30, 0.01, -0.01], [0.01, 0.35, 0.005], [-0.01, 0.005, 0.32]]
)


# ---- independent re-simulation through Pinocchio's ABA --------------------------------------
def _pin_rate(mode, model, data, x, u):
    if mode == "granite":
        q = np.array([x[0], x[1], np.cos(x[2]), np.sin(x[2])])
        v = x[3:6]
        a = pin.aba(model, data, q, v, u)
        c, s = np.cos(x[2]), np.sin(x[2])
        return np.r_[c * v[0] - s * v[1], s * v[0] + c * v[1], v[2], a]
    quat = x[3:7] / np.linalg.norm(x[3:7])
    q = np.r_[x[0:3], quat]
    v = x[7:13]
    a = pin.aba(model, data, q, v, u)
    rot = pin.Quaternion(quat[3], *quat[:3]).toRotationMatrix()
    qv, qw, w = x[3:6], x[6], v[3:6]
    q_dot = 0.5 * np.r_[qw * w + np.cross(qv, w), -qv @ w]
    return np.r_[rot @ v[:3], q_dot, a]


def simulate_pinocchio(mode, body, x0, inputs, dt):
    """RK4 of the state with pin.aba on a one-body model carrying ``body``."""
    model = rigid_body_model(mode, body)
    data = model.createData()
    x = np.asarray(x0, float).copy()
    out = [x.copy()]
    for u in inputs:
        k1 = _pin_rate(mode, model, data, x, u)
        k2 = _pin_rate(mode, model, data, x + dt / 2 * k1, u)
        k3 = _pin_rate(mode, model, data, x + dt / 2 * k2, u)
        k4 = _pin_rate(mode, model, data, x + dt * k3, u)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if mode == "iss":
            x[3:7] /= np.linalg.norm(x[3:7])
        out.append(x.copy())
    return np.array(out)


def twists(mode, states):
    return states[:, 7:13] if mode == "iss" else states[:, 3:6]


def check_feasible(planner, plan, states_pin, waypoint, eta):
    """Every constraint on the Pinocchio re-simulation of the planned inputs."""
    cfg, lim = planner.settings, planner.limits
    lay = planner.dynamics.mode
    mass = planner._named(eta)[0]
    u_max = planner.input_bound(mass)
    assert np.all(u_max <= planner.u_max)
    assert np.all(np.abs(plan.inputs) <= u_max * (1 + 1e-6) + 1e-9)
    np.testing.assert_allclose(states_pin, plan.states, atol=2e-6)
    for x in states_pin[1:]:
        assert np.linalg.norm(x[lay.velocity]) <= lim.velocity_mps * (1 + 1e-4)
        assert np.linalg.norm(x[lay.angular_velocity]) <= lim.angular_rate_radps * (1 + 1e-4)
        for c in planner.nlps.constraints:
            assert c.value(x[lay.position]) >= -1e-4
    x_end = states_pin[-1]
    d = planner.dynamics.difference(waypoint, x_end)
    npos = len(range(*lay.position.indices(99)))
    assert np.all(np.abs(d[:npos]) <= cfg.terminal_position_tol_m + 1e-4)
    assert np.all(
        np.abs(x_end[lay.velocity] - waypoint[lay.velocity]) <= cfg.terminal_velocity_tol_mps + 1e-4
    )
    assert np.all(
        np.abs(x_end[lay.angular_velocity] - waypoint[lay.angular_velocity])
        <= cfg.terminal_angular_rate_tol_radps + 1e-4
    )


# ---- granite (3-DOF) fixtures ---------------------------------------------------------------
@pytest.fixture(scope="module")
def granite_coords():
    return ParameterCoordinates("granite", ("m", "cx", "cy", "Izz"), GRANITE_BODY)


@pytest.fixture(scope="module")
def granite_prior(granite_coords):
    std = np.array([0.1, 0.02, 0.02, 0.2])  # log m, cx [m], cy [m], log Izz
    return granite_coords.from_parameters(GRANITE_BODY), np.diag(1 / std**2), 1 / std**2


GRANITE_WORLD = (sphere_keep_out([0.15, 0.1], 0.04), BoxKeepIn([-0.8, -0.8], [0.8, 0.8]))


@pytest.fixture(scope="module")
def granite_planner(granite_coords):
    return make_planner("granite", GRANITE_WORLD, granite_coords.to_named_fn)


@pytest.fixture(scope="module")
def capped_planner(granite_coords):
    """RTI-like iteration caps (the real-time option): warm 4, cold 20 iterations."""
    return make_planner(
        "granite",
        GRANITE_WORLD,
        granite_coords.to_named_fn,
        warm_iteration_cap=4,
        cold_iteration_cap=20,
    )


START = np.zeros(6)
WAYPOINT = np.array([0.3, 0.2, 0.0, 0.0, 0.0, 0.0])


def test_planner_step_equals_free_flyer_dynamics():
    rng = np.random.default_rng(0)
    for mode, body in (("granite", GRANITE_BODY), ("iss", ISS_BODY)):
        planner_model = make_planner(mode, horizon_steps=3).model
        dyn = FreeFlyerDynamics(mode, "named")
        theta = body.planar() if mode == "granite" else body.named()
        for _ in range(3):
            x = rng.normal(size=dyn.nx) * 0.2
            if mode == "iss":
                x[3:7] /= np.linalg.norm(x[3:7])
            u = rng.normal(size=dyn.nu) * 0.3
            np.testing.assert_allclose(
                planner_model.dynamics_step(x, u, theta, 0.3),
                dyn.step_numeric(x, u, theta, 0.3),
                atol=1e-12,
            )


def test_planner_fim_matches_estimation_fisher(granite_planner, granite_coords, granite_prior):
    """The planner's own (RK4-sensitivity) FIM equals the estimator's FisherModel along a plan."""
    eta, prior, w = granite_prior
    plan = granite_planner.plan(START, WAYPOINT, eta, prior, gamma=0.0, weights=w, warm_start=False)
    assert plan.success
    fisher = FisherModel(granite_coords, TWIST_STD)
    f_ref = fisher_information(
        fisher, twists("granite", plan.states).T, plan.inputs.T, eta, plan.dt_s
    )
    # default sensitivity step is explicit Euler (cheaper): close to RK4, not equal
    rk4 = make_planner(
        "granite", (), granite_coords.to_named_fn, sensitivity="rk4", horizon_steps=3
    ).model
    _, f_rk4 = rk4.rollout_information(plan.states, plan.inputs, eta, plan.dt_s)
    np.testing.assert_allclose(f_rk4, f_ref, rtol=1e-8, atol=1e-8 * np.abs(f_ref).max())
    np.testing.assert_allclose(plan.information, f_ref, rtol=0.1, atol=0.02 * np.abs(f_ref).max())


def test_information_aware_plan_beats_gamma_zero_granite(
    granite_planner, granite_coords, granite_prior
):
    eta, prior, w = granite_prior
    fisher = FisherModel(granite_coords, TWIST_STD)
    outcome = {}
    for gamma in (0.0, 1000.0):
        plan = granite_planner.plan(START, WAYPOINT, eta, prior, gamma, weights=w, warm_start=False)
        assert plan.success, plan.message
        assert plan.status == "solved" and plan.fallback_used is None
        states_pin = simulate_pinocchio("granite", GRANITE_BODY, START, plan.inputs, plan.dt_s)
        check_feasible(granite_planner, plan, states_pin, WAYPOINT, eta)
        # information of the Pinocchio trajectory, by the estimator's FIM code
        f = fisher_information(
            fisher, twists("granite", states_pin).T, plan.inputs.T, eta, plan.dt_s
        )
        outcome[gamma] = criterion_value(prior + f, w, "A")
    assert outcome[1000.0] < 0.7 * outcome[0.0], outcome


def test_warm_start_receding_horizon(granite_planner, granite_prior):
    eta, prior, w = granite_prior
    first = granite_planner.plan(START, WAYPOINT, eta, prior, 10.0, weights=w, warm_start=False)
    assert first.success
    x_now = first.states[4]
    second = granite_planner.plan(x_now, WAYPOINT, eta * 1.01, prior * 1.5, 5.0, weights=w)
    assert second.success, second.message
    np.testing.assert_allclose(second.states[0], x_now)
    m, cx, cy, izz = np.asarray(granite_planner.parameter_map(eta * 1.01)).ravel()
    body = InertialParameters(m, [cx, cy, 0.0], np.diag([izz, izz, izz]))
    states_pin = simulate_pinocchio("granite", body, x_now, second.inputs, second.dt_s)
    check_feasible(granite_planner, second, states_pin, WAYPOINT, eta * 1.01)


def test_capped_warm_replan_is_feasible_and_informative(capped_planner, granite_prior):
    """RTI-like warm replans (iteration cap): feasible on Pinocchio, still informative."""
    granite_planner = capped_planner
    eta, prior, w = granite_prior
    cap = granite_planner.settings.warm_iteration_cap
    first = granite_planner.plan(START, WAYPOINT, eta, prior, 1000.0, weights=w, warm_start=False)
    assert first.success
    x_now = first.states[3]
    second = granite_planner.plan(x_now, WAYPOINT, eta, prior, 1000.0, weights=w)
    assert second.success and second.status == "solved", second.message
    assert second.iterations <= WARM_CAPPED_ATTEMPTS * (cap + 1), second.message
    states_pin = simulate_pinocchio("granite", GRANITE_BODY, x_now, second.inputs, second.dt_s)
    check_feasible(granite_planner, second, states_pin, WAYPOINT, eta)
    tracking = granite_planner.plan(x_now, WAYPOINT, eta, prior, 0.0, weights=w, warm_start=False)
    assert second.criterion < 0.8 * tracking.criterion, (second.criterion, tracking.criterion)


def test_capped_cold_plan_is_feasible_and_informative(capped_planner, granite_prior):
    """Cold gamma > 0 solve stopped at the cold cap: feasible on Pinocchio, informative."""
    granite_planner = capped_planner
    eta, prior, w = granite_prior
    cap = granite_planner.strategy.cold_iteration_cap
    assert cap is not None
    plan = granite_planner.plan(START, WAYPOINT, eta, prior, 1000.0, weights=w, warm_start=False)
    assert plan.success and plan.status == "solved", plan.message
    assert plan.iterations <= cap + 1, plan.message
    states_pin = simulate_pinocchio("granite", GRANITE_BODY, START, plan.inputs, plan.dt_s)
    check_feasible(granite_planner, plan, states_pin, WAYPOINT, eta)
    tracking = granite_planner.plan(START, WAYPOINT, eta, prior, 0.0, weights=w, warm_start=False)
    assert plan.criterion < 0.8 * tracking.criterion, (plan.criterion, tracking.criterion)


def test_nan_parameter_returns_fallback(granite_coords, granite_prior):
    eta, prior, w = granite_prior
    planner = make_planner("granite", (), granite_coords.to_named_fn, horizon_steps=20)
    bad = eta.copy()
    bad[0] = np.nan
    plan = planner.plan(START, WAYPOINT, bad, prior, 10.0, weights=w)
    assert plan.status == "invalid_input" and not plan.success
    assert plan.fallback_used == "hold"
    assert plan.states.shape == (21, 6) and np.all(plan.inputs == 0)
    good = planner.plan(START, np.r_[0.1, 0.05, 0, 0, 0, 0], eta, prior, 10.0, weights=w)
    assert good.success
    again = planner.plan(good.states[3], WAYPOINT, bad, prior, 10.0, weights=w)
    assert again.status == "invalid_input" and again.fallback_used == "shifted_previous"
    np.testing.assert_allclose(again.states[:-3], good.states[3:])
    nan_prior = planner.plan(START, WAYPOINT, eta, prior * np.nan, 1.0)
    assert nan_prior.status == "invalid_input"


def test_infeasible_start_returns_fallback(granite_coords, granite_prior):
    eta, prior, w = granite_prior
    planner = make_planner(
        "granite",
        [sphere_keep_out([0.0, 0.0], 0.1)],
        granite_coords.to_named_fn,
        horizon_steps=20,
        max_iter=60,
    )
    plan = planner.plan(START, WAYPOINT, eta, prior, 10.0, weights=w)
    assert not plan.success
    assert plan.status in ("solver_failed", "infeasible_solution")
    assert plan.fallback_used == "braking"
    assert np.all(np.isfinite(plan.states)) and plan.states.shape == (21, 6)


def test_iss_information_aware_plan_beats_gamma_zero():
    """6-DOF through the same code path (projected criterion), short horizon."""
    coords = ParameterCoordinates(
        "iss", ("m", "cx", "cy", "cz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"), ISS_BODY
    )
    eta = coords.from_parameters(ISS_BODY)
    std = np.array([0.1, 0.02, 0.02, 0.02, 0.2, 0.2, 0.2, 0.05, 0.05, 0.05])
    prior, w = np.diag(1 / std**2), 1 / std**2
    planner = make_planner(
        "iss",
        [sphere_keep_out([0.1, 0.05, 0.05], 0.03)],
        coords.to_named_fn,
        horizon_steps=16,
        directions=3,
        max_iter=150,
    )
    x0 = np.r_[0, 0, 0, 0, 0, 0, 1, np.zeros(6)]
    xg = np.r_[0.15, 0.1, 0.05, 0, 0, 0, 1, np.zeros(6)]
    fisher = FisherModel(coords, TWIST_STD)
    outcome = {}
    for gamma in (0.0, 10.0):
        plan = planner.plan(x0, xg, eta, prior, gamma, weights=w, warm_start=False)
        assert plan.success, plan.message
        states_pin = simulate_pinocchio("iss", ISS_BODY, x0, plan.inputs, plan.dt_s)
        check_feasible(planner, plan, states_pin, xg, eta)
        f = fisher_information(fisher, twists("iss", states_pin).T, plan.inputs.T, eta, plan.dt_s)
        outcome[gamma] = criterion_value(prior + f, w, "A")
    assert outcome[10.0] < 0.9 * outcome[0.0], outcome


def test_iss_informative_solve_past_its_cap_gives_the_presolved_plan():
    """A cold informative solve that does not converge in its cap: the gamma = 0 presolve."""
    coords = ParameterCoordinates(
        "iss", ("m", "cx", "cy", "cz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"), ISS_BODY
    )
    eta = coords.from_parameters(ISS_BODY)
    prior = np.diag(np.full(10, 100.0))
    planner = make_planner("iss", (), coords.to_named_fn, horizon_steps=16, info_max_iter=2)
    solves = []
    solve = planner.nlps.solve
    planner.nlps.solve = lambda *a, **k: solves.append(a[3]) or solve(*a, **k)
    x0 = np.r_[0, 0, 0, 0, 0, 0, 1, np.zeros(6)]
    xg = np.r_[0.15, 0.1, 0.05, 0, 0, 0, 1, np.zeros(6)]
    plan = planner.plan(x0, xg, eta, prior, 10.0, warm_start=False)
    assert solves == [0.0, 10.0]  # the presolve, the capped informative solve: no re-solve
    assert plan.fallback_used == "gamma_zero" and plan.gamma == 0.0
    assert plan.status == "solver_failed"  # the informative solve's
    nominal = planner.plan(x0, xg, eta, prior, 0.0, warm_start=False)
    assert nominal.success and np.array_equal(plan.states, nominal.states)


class _NeverReturns:
    """Stands in for a built nlpsol whose solve never ends (fatrop's NaN-KKT hang)."""

    def __call__(self, **inputs):
        import time

        while True:
            time.sleep(1.0)

    def stats(self):
        return {}


def test_replan_deadline_abandons_a_hung_solve_and_falls_back(granite_coords, granite_prior):
    """A solve that never returns is abandoned at the replan's budget; a fallback comes back."""
    eta, prior, w = granite_prior
    planner = make_planner(
        "granite",
        (),
        granite_coords.to_named_fn,
        horizon_steps=10,
        replan_period_s=1.0,
        time_budget_fraction=0.5,
    )
    good = planner.plan(START, np.r_[0.05, 0.02, 0, 0, 0, 0], eta, prior, 0.0, weights=w)
    assert good.success and good.deadline_misses == 0
    for nlp in (planner.nlps.cold, planner.nlps.warm, *planner.nlps.tracking.values()):
        object.__setattr__(nlp, "solver", _NeverReturns())
    plan = planner.plan(good.states[2], np.r_[0.05, 0.02, 0, 0, 0, 0], eta, prior, 10.0, weights=w)
    assert plan.status == "deadline" and not plan.success
    # the informative solve at its share of the budget, the gamma = 0 one at the budget
    assert plan.deadline_misses == 2
    assert plan.fallback_used == "shifted_previous"


def test_hung_informative_solve_leaves_the_budget_for_the_gamma_zero_plan(
    granite_coords, granite_prior
):
    """Abandoned at its share of the budget, an informative solve gives way to gamma = 0."""
    eta, prior, w = granite_prior
    planner = make_planner(
        "granite", (), granite_coords.to_named_fn, horizon_steps=10, replan_period_s=2.0
    )
    for nlp in (planner.nlps.cold, planner.nlps.warm):
        object.__setattr__(nlp, "solver", _NeverReturns())
    waypoint = np.r_[0.05, 0.02, 0, 0, 0, 0]
    plan = planner.plan(START, waypoint, eta, prior, 10.0, weights=w, warm_start=False)
    share = INFORMATIVE_BUDGET_SHARE * planner.settings.time_budget_s
    assert plan.status == "deadline" and plan.deadline_misses == 1
    assert plan.fallback_used == "gamma_zero" and plan.gamma == 0.0
    assert share <= plan.solve_time_s < planner.settings.time_budget_s
    nominal = planner.plan(START, waypoint, eta, prior, 0.0, weights=w, warm_start=False)
    assert np.array_equal(plan.states, nominal.states)  # the same cold gamma = 0 solve


def test_plan_keeps_the_flight_modes_acceleration(granite_coords, granite_prior):
    """Each force axis within mass * accel_mps2 (the flight mode), the bound active."""
    eta, prior, w = granite_prior
    mass = GRANITE_BODY.mass_kg
    peaks = {}
    for accel in (0.01, 1.0):  # the flight mode's bound below / above the actuators'
        limits = Limits(
            force_body_N=LIMITS.force_body_N, torque_body_Nm=LIMITS.torque_body_Nm, accel_mps2=accel
        )
        planner = LocalPlanner(
            LocalPlannerSettings(),
            "granite",
            limits,
            TWIST_STD,
            GRANITE_WORLD,
            granite_coords.to_named_fn,
        )
        bound = planner.input_bound(mass)
        np.testing.assert_allclose(bound[:2], np.minimum(0.4, mass * accel))
        plan = planner.plan(START, WAYPOINT, eta, prior, 0.0, weights=w, warm_start=False)
        assert plan.success, plan.message
        states_pin = simulate_pinocchio("granite", GRANITE_BODY, START, plan.inputs, plan.dt_s)
        check_feasible(planner, plan, states_pin, WAYPOINT, eta)
        peaks[accel] = float(np.max(np.abs(plan.inputs[:, :2])))
    assert peaks[0.01] == pytest.approx(mass * 0.01, rel=1e-3)  # saturated at the bound
    assert peaks[1.0] > 1.2 * mass * 0.01  # the actuators alone allow more
