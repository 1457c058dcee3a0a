"""The identification manoeuvre: a closed-form reference that starts and ends at rest, within
the actuators, flown by the loop before the transfer."""

import numpy as np
import pytest

import rattle6d
from rattle6d.dynamics import FreeFlyerDynamics
from rattle6d.dynamics.state import rotation_world_body, velocity_world
from rattle6d.loop.components import start_state
from rattle6d.loop.excitation import ExcitationReference, ExcitationSettings


def _reference(name: str, **settings):
    scenario = rattle6d.load_scenario(name)
    x0 = start_state(scenario)
    theta = np.array(
        [
            rattle6d.load_robot(scenario.robot).parameters.as_dict()[n]
            for n in scenario.mode.parameter_names
        ]
    )
    ref = ExcitationReference(
        ExcitationSettings(duration_s=40.0, **settings), scenario.mode, scenario.limits, x0, theta
    )
    return scenario, x0, theta, ref


@pytest.mark.parametrize("name", ["granite_short", "iss_jpm_cargo"])
def test_starts_and_ends_at_the_start_at_rest(name):
    scenario, x0, _, ref = _reference(name)
    mode = scenario.mode
    for t in (0.0, 40.0):
        x = ref.state(t)
        np.testing.assert_allclose(x[mode.position], x0[mode.position], atol=1e-12)
        np.testing.assert_allclose(
            rotation_world_body(mode, x), rotation_world_body(mode, x0), atol=1e-9
        )
        np.testing.assert_allclose(x[mode.twist], 0.0, atol=1e-6)
    assert np.all(ref.amplitude > 0)


@pytest.mark.parametrize("name", ["granite_short", "iss_jpm_cargo"])
def test_twist_is_the_derivative_of_the_pose(name):
    scenario, _, _, ref = _reference(name)
    mode, h = scenario.mode, 1e-3
    for t in (3.3, 17.0, 29.4):
        x = ref.state(t)
        v_fd = (ref.state(t + h)[mode.position] - ref.state(t - h)[mode.position]) / (2 * h)
        np.testing.assert_allclose(velocity_world(mode, x), v_fd, rtol=1e-5, atol=1e-9)
        r_a = rotation_world_body(mode, ref.state(t - h))
        r_b = rotation_world_body(mode, ref.state(t + h))
        skew = (r_a.T @ r_b - r_b.T @ r_a) / (4 * h)  # R^T dR/dt, antisymmetric part
        w_fd = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
        w = x[mode.angular_velocity]
        np.testing.assert_allclose(w, w_fd[2:] if mode.planar else w_fd, rtol=1e-4, atol=1e-9)


@pytest.mark.parametrize("name", ["granite_short", "iss_jpm_cargo"])
def test_feed_forward_stays_within_the_bounds_and_the_offsets_within_their_caps(name):
    scenario, _, theta, ref = _reference(name, force_fraction=0.5)
    mode = scenario.mode
    dyn = FreeFlyerDynamics(mode, "named")
    bound = scenario.limits.wrench_bound(mode)
    _, inputs = ref.plan(dyn, theta, 0.1, bound)
    # the peak is the fraction on the most loaded axis (the CoM couples force into torque)
    assert 0.45 < np.max(np.abs(inputs) / bound) <= 0.5 * (1 + 1e-3)
    offsets = np.array([ref.offsets(t) for t in np.linspace(0, 40, 801)])
    assert np.all(np.abs(offsets) <= ref.amplitude + 1e-12)
    assert np.all(ref.amplitude[: mode.n_lin] <= 0.1) and np.all(ref.amplitude[mode.n_lin :] <= 0.5)


def test_the_loop_excites_then_transfers_and_learns_before_moving_on():
    scenario = rattle6d.load_scenario("granite_short", ["run.excitation.duration_s=20"])
    result = rattle6d.run(scenario, seed=0, nominal=True)
    s, log = result.summary, result.run_log()
    assert result.status == "reached" and s["time_to_goal_s"] > 20.0
    before = log.t_s <= 20.0
    x0 = start_state(scenario)
    excursion = np.linalg.norm(log.x_true[before, :2] - x0[:2], axis=1)
    assert 0.01 < excursion.max() < 0.25  # it moved around the start, not towards the goal
    assert np.linalg.norm(log.x_true[np.argmin(np.abs(log.t_s - 20.0)), :2] - x0[:2]) < 0.05
    assert log.local_plan_t0_s[0] == 0.0 and log.local_plan_t0_s[1] >= 20.0 - 1e-9
    # the manoeuvre alone pins the mass and the inertia below 5 % of their prior spread
    std_at_20 = log.theta_std[before][-1]
    prior = scenario.estimator.prior_std
    for j, name in enumerate(log.param_names):
        assert std_at_20[j] < 0.2 * prior[name], name


def test_a_manoeuvre_that_leaves_free_space_is_refused_in_one_line(capsys):
    from rattle6d.cli import main

    code = main(
        [
            "run",
            "granite_short",
            "--quiet",
            "--set",
            "start.position_m=[0.78, 0.3]",
            "--set",
            "run.excitation.duration_s=30",
            "--set",
            "run.excitation.base_frequency_hz=0.02",
            "--set",
            "run.excitation.max_offset_m=1.0",
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "run.excitation" in err[0] and "max_offset_m" in err[0]
