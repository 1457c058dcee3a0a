"""End to end: the RATTLE loop on a short granite scenario, its files and failure paths."""

import json
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest

import rattle6d
from rattle6d.cli import main
from rattle6d.viz import RunLog

ROOT = Path(__file__).resolve().parents[2]
SHORT = ROOT / "scenarios" / "granite_short.toml"


@pytest.fixture(scope="module")
def short_scenario():
    return rattle6d.load_scenario(SHORT)


@pytest.fixture(scope="module")
def short_run(short_scenario, tmp_path_factory):
    result = rattle6d.run(short_scenario, seed=3)
    out = result.write(tmp_path_factory.mktemp("run"))
    return result, out


def test_short_run_reaches_the_goal_without_collision(short_run, short_scenario):
    result, _ = short_run
    s = result.summary
    assert s["status"] == "reached" and s["reached_goal"]
    assert 0 < s["time_to_goal_s"] < short_scenario.run.time_limit_s
    assert s["min_clearance_m"] > 0
    final = result.outcome.trace.x_true[-1]
    goal = np.asarray(short_scenario.goal.position_m[:2])
    assert np.linalg.norm(final[:2] - goal) <= short_scenario.goal.tolerance_m
    # inputs within the actuator limits
    u = np.asarray(result.outcome.trace.u_cmd)
    assert np.all(np.abs(u[:, :2]) <= 0.4 + 1e-9) and np.all(np.abs(u[:, 2]) <= 0.04 + 1e-9)


def test_estimates_improve_on_the_prior(short_run, short_scenario):
    result, _ = short_run
    s = result.summary
    guess, prior_std = short_scenario.estimator.initial_guess, short_scenario.estimator.prior_std
    for name in ("m", "cy", "Izz"):
        err0 = abs(guess[name] - s["theta_true"][name])
        err = abs(s["theta_est"][name] - s["theta_true"][name])
        assert err < 0.2 * err0, name
        assert s["theta_std"][name] < 0.2 * prior_std[name], name
    assert abs(s["theta_est"]["m"] - s["theta_true"]["m"]) / s["theta_true"]["m"] < 0.02
    # the filter is efficient against its own posterior CRLB along the executed path
    assert 0.8 < s["crlb_efficiency"] < 1.3
    assert s["nees"] is not None and s["nees"] < 20


def test_time_to_precision_is_read_off_the_logged_std(short_run):
    result, _ = short_run
    s, log = result.summary, result.run_log()
    for j, name in enumerate(log.param_names):
        target, t_hit = s["precision_target_std"][name], s["time_to_precision_s"][name]
        if t_hit is None:
            assert log.theta_std[-1, j] > target, name
            continue
        after = log.t_s >= t_hit - 1e-12
        assert np.all(log.theta_std[after, j] <= target), name
        assert log.theta_std[~after, j][-1] > target or t_hit == log.t_s[0], name
    times = list(s["time_to_precision_s"].values())
    assert s["time_to_precision_all_s"] == (None if None in times else max(times))
    # a looser target, reached by every parameter: the fuel summed up to that step
    from dataclasses import replace

    from rattle6d.loop.result import summarise

    loose = replace(result.scenario, run=replace(result.scenario.run, precision_fraction=0.1))
    s = summarise(result.outcome, loose, result.seed, nominal=False)
    assert s["time_to_precision_all_s"] is not None
    done = log.t_s <= s["time_to_precision_all_s"] + 1e-9
    dt = 1.0 / result.scenario.controller.rate_hz
    expected = np.sum(np.linalg.norm(log.u_cmd[done, :2], axis=1)) * dt
    assert s["fuel_to_precision_Ns"] == pytest.approx(expected, rel=1e-12)
    assert s["fuel_to_precision_Ns"] < s["fuel_Ns"]


def test_every_output_file_exists_and_parses(short_run):
    result, out = short_run
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "status",
        "reached_goal",
        "time_to_goal_s",
        "fuel_Ns",
        "info_aware",
        "theta_true",
        "theta_est",
        "theta_std",
        "nees",
        "crlb_efficiency",
        "min_clearance_m",
        "wall_time_s",
        "real_time_factor",
        "local_plan_ms",
        "nmpc_ms",
        "fallbacks",
    ):
        assert key in summary, key
    assert set(summary["theta_est"]) == {"m", "cx", "cy", "Izz"}
    assert summary["fuel_Ns"] > 0 and summary["real_time_factor"] > 1
    log = RunLog.load_npz(out / "log.npz")
    assert log.x_true.shape == (len(log.t_s), 6) and log.theta_est.shape[1] == 4
    np.testing.assert_allclose(log.x_true, np.asarray(result.outcome.trace.x_true))
    for png in ("estimates.png", "trajectory.png"):
        image = mpimg.imread(out / png)
        assert image.shape[0] > 300 and image.shape[1] > 300
    html = (out / "scene.html").read_text()
    assert "<html" in html.lower() and 'src="http' not in html
    assert len(html) > 100_000
    assert not list(out.glob(".*"))  # no temporary leftovers


def test_cli_run_writes_the_folder_and_exits_zero(tmp_path, capsys):
    code = main(["run", str(SHORT), "--seed", "1", "--quiet", "--out", str(tmp_path / "r")])
    assert code == 0
    assert "status" in capsys.readouterr().out
    assert json.loads((tmp_path / "r" / "summary.json").read_text())["status"] == "reached"


def test_injected_solver_failures_and_nan_measurements_do_not_stop_the_run(short_scenario):
    def inject(what, t):
        if what == "local":
            return t < 7.0  # the first two local plans fail
        if what == "nmpc":
            return 5.0 <= t < 5.35  # a few NMPC steps get a NaN parameter vector
        return 2.0 <= t < 3.0  # a second of NaN twists

    result = rattle6d.run(short_scenario, seed=4, inject=inject)
    s = result.summary
    assert s["status"] == "reached"
    assert s["fallbacks"]["nmpc"] >= 3
    assert s["fallbacks"]["local_plan"] >= 2
    assert s["fallbacks"]["skipped_measurements"] >= 60


def test_bad_scenario_is_one_line_exit_two(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(SHORT.read_text().replace("tolerance_m = 0.05", "tolerance_m = -1"))
    assert main(["run", str(bad), "--quiet", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "goal.tolerance_m" in err[0]
    assert not (tmp_path / "o").exists()


def test_information_term_changes_the_plan_and_the_learning(short_scenario, short_run):
    """Nominal (gamma = 0) vs info-aware between the same states on a short horizon."""
    info, _ = short_run
    nominal = rattle6d.run(short_scenario, seed=3, nominal=True)
    assert nominal.summary["info_aware"] is False and nominal.summary["status"] == "reached"
    first_info = info.outcome.trace.local_plans[0]
    first_nominal = nominal.outcome.trace.local_plans[0]
    np.testing.assert_allclose(first_info[0], first_nominal[0])  # same start state
    assert np.max(np.abs(first_info - first_nominal)) > 5e-3  # the excitation moved the plan
    assert info.outcome.trace.gamma[0] > 0 and max(nominal.outcome.trace.gamma) == 0
    # and it pays: the rotational inertia is learnt better
    assert info.summary["theta_std"]["Izz"] < nominal.summary["theta_std"]["Izz"]


def test_room_scenario_goes_through_the_narrow_opening_without_collision():
    """The paper's "test setup" room: every local plan is re-checked against Coal."""
    scenario = rattle6d.load_scenario(ROOT / "scenarios" / "granite_room.toml")
    result = rattle6d.run(scenario, seed=0)
    s = result.summary
    assert s["status"] == "reached", s["status"]
    assert s["min_clearance_m"] > 0
    x = np.asarray(result.outcome.trace.x_true)
    assert x[0, 0] > 0.2 > x[-1, 0]  # crossed the wall at x = 0.2 m


def test_scripted_obstacle_triggers_a_global_replan_and_is_avoided(tmp_path):
    text = (
        (ROOT / "scenarios" / "granite_payload.toml").read_text()
        + """
[[run.obstacle_events]]
time_s = 4.0
obstacle = { type = "sphere", center_m = [-0.35, 0.1], radius_m = 0.04, name = "dropped tool" }
"""
    )
    path = tmp_path / "granite_obstacle.toml"
    path.write_text(text)
    scenario = rattle6d.load_scenario(path)
    result = rattle6d.run(scenario, seed=0)
    s = result.summary
    assert s["fallbacks"]["global_replans"] >= 1
    assert s["fallbacks"]["global_replan_failures"] == 0
    assert len(result.outcome.trace.global_plans) >= 2
    assert s["status"] == "reached" and s["min_clearance_m"] > 0
    # min_clearance_m after the event is measured in a world that holds the tool; and
    # CM0 itself never came near it
    from rattle6d.world.geometry import SphereObstacle

    final_xy = np.asarray(result.outcome.trace.x_true)[:, :2]
    tool = SphereObstacle((-0.35, 0.1, 0.0), (0, 0, 0), 0.04)
    assert np.min(np.linalg.norm(final_xy - np.asarray(tool.center_m[:2]), axis=1)) > 0.04


def test_payload_grasped_mid_run_restarts_learning(tmp_path):
    text = (
        SHORT.read_text().replace(
            'attachments = ["carriage.urdf", "granite_payload.urdf"]\n'
            'payload = "granite_payload.urdf"',
            'attachments = ["carriage.urdf"]',
        )
        + """
[[simulator.payload_changes]]
time_s = 3.0
payload = "granite_payload.urdf"
"""
    )
    path = tmp_path / "grasp.toml"
    path.write_text(text)
    result = rattle6d.run(rattle6d.load_scenario(path), seed=2)
    s = result.summary
    assert s["status"] == "reached"
    assert s["fallbacks"]["payload_changes"] == 1
    assert s["estimator_counters"]["reinflations"] == 1
    tr = result.outcome.trace
    t = np.asarray(tr.t_s)
    m_true = np.asarray(tr.theta_true)[:, 0]
    assert m_true[t < 2.9].max() == pytest.approx(19.568, abs=1e-3)
    assert m_true[-1] == pytest.approx(31.368, abs=1e-3)
    m_est = np.asarray(tr.theta_est)[:, 0]
    std = np.asarray(tr.theta_std)[:, 0]
    before = np.argmax(t >= 2.9)
    after = np.argmax(t >= 3.2)
    assert std[after] > 5 * std[before]  # covariance re-opened at the grasp
    assert abs(m_est[before] - 19.568) / 19.568 < 0.05  # learnt the robot alone first
    # then the robot with its payload: within 3 sigma of the truth, sigma below 2 %
    assert abs(m_est[-1] - 31.368) < 3 * std[-1] and std[-1] < 0.02 * 31.368


def test_localization_outage_holds_the_robot_at_rest_then_reaches_the_goal():
    """10 s without a single measurement: the loop stops the robot, then resumes."""
    scenario = rattle6d.load_scenario("granite_short", ["simulator.sensors.outages=[[4.0, 10.0]]"])
    result = rattle6d.run(scenario, seed=0)
    s = result.summary
    assert s["status"] == "reached", s["status"]
    assert s["min_clearance_m"] > 0
    loc = s["localization"]
    assert loc["outages"] == 1 and 9.0 <= loc["hold_s"] <= 10.0
    assert loc["max_stale_s"] == pytest.approx(10.0, abs=0.1)
    (t_hold, what_hold), (t_resume, what_resume) = [(e["time_s"], e["event"]) for e in s["events"]]
    assert what_hold.startswith("hold") and what_resume.startswith("resume")
    assert 4.0 < t_hold <= 4.0 + scenario.run.stale_measurement_s + 0.11
    assert 14.0 <= t_resume <= 14.2
    tr = result.outcome.trace
    t = np.asarray(tr.t_s)
    speed = np.linalg.norm(np.asarray(tr.x_true)[:, 3:5], axis=1)
    at_rest = (t > t_hold + 3.0) & (t < t_resume)
    assert np.median(speed[at_rest]) < 0.015  # brought to a controlled stop
    assert any(t0 >= t_resume for t0 in tr.local_plan_t0_s)  # replanned on resuming
