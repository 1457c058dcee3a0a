"""Scenario files: every shipped file parses; every kind of error names file, key and rule."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from rattle6d.exceptions import ScenarioError
from rattle6d.model.spec import URDF_DIR
from rattle6d.scenario import SECTIONS, load_scenario, with_clutter_seed
from rattle6d.world import BoxObstacle, CylinderObstacle, EllipsoidObstacle, SphereObstacle

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
SHIPPED = sorted(SCENARIOS.glob("*.toml"))

MINIMAL = """
mode = "granite"
[robot]
attachments = ["carriage.urdf"]
[start]
position_m = [0.0, 0.0]
[goal]
position_m = [0.5, 0.5]
[world]
[[world.keep_in]]
min_m = [-1.0, -1.0]
max_m = [1.0, 1.0]
[[world.obstacles]]
type = "sphere"
center_m = [0.5, -0.5]
radius_m = 0.1
"""


def write(tmp_path: Path, text: str, name: str = "case.toml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_every_shipped_scenario_parses():
    names = {p.stem for p in SHIPPED}
    assert {
        "granite_payload",
        "granite_room",
        "granite_clutter",
        "iss_jpm_cargo",
        "iss_node2_to_jpm",
    } <= names
    for path in SHIPPED:
        s = load_scenario(path)
        assert s.name == path.stem
        assert s.world.keep_in
        assert s.world.point_in_keep_in(s.start.position_m)
        assert s.world.point_blocked_by(s.goal.position_m) is None
        assert s.robot.urdf == URDF_DIR / "astrobee.urdf"
        assert s.global_planner.waypoint_period_s == 2.0


def test_granite_payload_matches_the_paper():
    s = load_scenario(SCENARIOS / "granite_payload.toml")
    assert s.mode.name == "granite" and s.translational_dim == 2
    assert s.start.position_m == (0.0, 0.6, 0.0)
    assert s.goal.position_m == (-0.4, -0.4, 0.0)
    assert [p.name for p in s.robot.attachments] == ["carriage.urdf", "granite_payload.urdf"]
    assert s.robot.payload == 1 and s.robot.mode.name == "granite"
    assert s.limits.force_body_N == (0.4, 0.4, 0.4)
    assert s.limits.velocity_mps == 0.2  # nominal flight mode
    assert s.estimator.parameters == ("m", "cx", "cy", "Izz")
    assert s.local_planner.dt_s == 0.3 and s.local_planner.horizon_steps == 40
    assert s.local_planner.info_weights == {"m": 30.0, "Izz": 10.0, "cx": 3.0, "cy": 3.0}
    assert s.global_planner.bounds_min_m == (-0.8, -0.8, 0.0)


def test_iss_scenarios_import_nasa_zones():
    s = load_scenario(SCENARIOS / "iss_jpm_cargo.toml")
    assert s.mode.name == "iss" and s.translational_dim == 3
    assert len(s.world.keep_in) == 26 and len(s.world.keep_out) == 8
    # First keep-out box has y1 > y2 in the file: corners are reordered.
    box = s.world.keep_out[0]
    assert box.min_m[1] == pytest.approx(-11.3668) and box.max_m[1] == pytest.approx(-10.0326)
    assert s.start.position_m == (10.8, -9.6, 4.8)
    assert s.goal.position_m == (10.8, -7.75, 5.2)
    assert s.estimator.parameters == (
        "m",
        "cx",
        "cy",
        "cz",
        "Ixx",
        "Iyy",
        "Izz",
        "Ixy",
        "Ixz",
        "Iyz",
    )


def test_clutter_is_regenerated_from_its_seed():
    s = load_scenario(SCENARIOS / "granite_clutter.toml")
    assert s.world.random is not None and s.world.random.density == 0.3
    again = with_clutter_seed(s, s.world.random.seed)
    assert again.world.obstacles == s.world.obstacles
    other = with_clutter_seed(s, 7)
    assert other.world.obstacles != s.world.obstacles
    # Independent density estimate: grown obstacles cover >= 30 % of the region.
    spec = other.world.random
    xs = np.linspace(spec.region_min_m[0], spec.region_max_m[0], 141)
    ys = np.linspace(spec.region_min_m[1], spec.region_max_m[1], 101)
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
    covered = np.zeros(len(pts), dtype=bool)
    for obs in other.world.obstacles:
        # A point is covered when the obstacle has a point within the robot radius:
        # probe 64 directions x 4 distances (a slight underestimate).
        for a in np.linspace(0, 2 * np.pi, 64, endpoint=False):
            for r in np.linspace(0.25, 1.0, 4) * spec.robot_radius_m:
                covered |= obs.contains(pts + r * np.array([np.cos(a), np.sin(a), 0.0]))
        covered |= obs.contains(pts)
    assert 0.28 <= covered.mean() <= 0.40
    for p in (other.start.position_m, other.goal.position_m):
        assert other.world.point_blocked_by(p) is None


def test_minimal_scenario_fills_defaults(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL))
    assert s.name == "case"
    # every section the file leaves out is its layer's own default object
    for key, cls in SECTIONS.items():
        assert getattr(s, key) == cls(), key
    assert s.global_planner.planner == "rrt" and s.global_planner.seed == 1
    assert s.simulator.rate_hz == 250.0 and s.simulator.sensors.rate_hz == 62.5
    assert s.controller.rate_hz == 10.0 and s.controller.horizon_steps == 20
    assert s.run.model_update_period_s == 16.0
    assert s.local_planner.gamma.kind == "exponential"
    assert s.limits.flight_mode == "nominal" and s.limits.accel_mps2 == 0.0175
    assert s.world.keep_in[0].min_m == (-1.0, -1.0, -1.0)
    assert isinstance(s.world.obstacles[0], SphereObstacle)


def test_flight_mode_sets_limit_defaults(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL + '\n[limits]\nflight_mode = "difficult"\n'))
    assert (s.limits.velocity_mps, s.limits.accel_mps2, s.limits.angular_rate_radps) == (
        0.4,
        0.02,
        0.5236,
    )


def test_every_obstacle_type_parses(tmp_path):
    text = (
        MINIMAL
        + """
[[world.obstacles]]
type = "box"
center_m = [0.8, 0.0]
size_m = [0.1, 0.2]
rpy_rad = [0.0, 0.0, 0.5]
[[world.obstacles]]
type = "ellipsoid"
center_m = [-0.8, 0.0]
radii_m = [0.1, 0.2]
[[world.obstacles]]
type = "cylinder"
center_m = [0.0, -0.8]
radius_m = 0.1
"""
    )
    s = load_scenario(write(tmp_path, text))
    kinds = [type(o) for o in s.world.obstacles]
    assert kinds == [SphereObstacle, BoxObstacle, EllipsoidObstacle, CylinderObstacle]
    assert s.world.obstacles[1].size_m == (0.1, 0.2, 2.0)  # 2-D box: tall prism


def test_payload_and_obstacle_events_parse(tmp_path):
    text = (
        MINIMAL
        + """
[simulator]
[[simulator.payload_changes]]
time_s = 30.0
payload = "granite_payload.urdf"
[[simulator.payload_changes]]
time_s = 5.0
payload = ""
[[run.obstacle_events]]
time_s = 20.0
obstacle = { type = "sphere", center_m = [0.0, 0.5], radius_m = 0.1 }
"""
    )
    s = load_scenario(write(tmp_path, text))
    changes = s.simulator.payload_changes
    assert [c.time_s for c in changes] == [5.0, 30.0]
    assert changes[0].spec.payload is None and len(changes[0].spec.attachments) == 1
    assert changes[1].spec.attachments[-1] == URDF_DIR / "granite_payload.urdf"
    assert changes[1].spec.payload == 1
    assert s.run.obstacle_events[0].obstacle.radius_m == 0.1


@pytest.mark.parametrize(
    ("patch", "message"),
    [
        (('mode = "granite"', 'mode = "moon"'), "mode must be one of granite, iss, got 'moon'"),
        (
            ("radius_m = 0.1", "radius_m = -0.1"),
            "world.obstacles[0].radius_m must be > 0, got -0.1",
        ),
        (("radius_m = 0.1", 'radius_m = "big"'), "world.obstacles[0].radius_m must be a number"),
        (
            ('type = "sphere"', 'type = "torus"'),
            "world.obstacles[0].type must be one of box, sphere, ellipsoid, cylinder",
        ),
        (
            ('mode = "granite"', 'bogus = 1\nmode = "granite"'),
            "unknown key 'bogus' (allowed here: ",
        ),
        (
            ("[start]", "bogus = 1\n[start]"),
            "unknown key 'robot.bogus' (allowed here: arm_configuration_rad, attachments, "
            "payload, urdf)",
        ),
        (("[goal]", "[goal]\nradius = 1"), "unknown key 'goal.radius'"),
        (
            ("position_m = [0.0, 0.0]", "position_m = [0.0]"),
            "start.position_m must be a list of 2 or 3 numbers",
        ),
        (
            ("position_m = [0.0, 0.0]", "position_m = [1.5, 0.0]"),
            "start.position_m must lie inside the keep-in zones, got [1.5, 0.0]",
        ),
        (
            ("position_m = [0.5, 0.5]", "position_m = [0.5, -0.5]"),
            "goal.position_m must be free, got [0.5, -0.5] inside world.obstacles[0]",
        ),
        (
            ("position_m = [0.0, 0.0]", "position_m = [0.0, 0.0]\nvelocity_mps = [0.3, 0.0]"),
            "start.velocity_mps must have a norm <= limits.velocity_mps = 0.2, got 0.3",
        ),
        (
            ("max_m = [1.0, 1.0]", "max_m = [-1.0, 1.0]"),
            "world.keep_in[0].max_m must be above min_m on every axis",
        ),
        (
            ('attachments = ["carriage.urdf"]', 'attachments = ["nothing.urdf"]'),
            "robot.attachments[0] names no URDF file",
        ),
        (
            (
                'attachments = ["carriage.urdf"]',
                'attachments = ["carriage.urdf"]\npayload = "x.urdf"',
            ),
            "robot.payload must be one of the attachments",
        ),
        (
            ("[world]", "[simulator]\nrate_hz = 100.0\n[world]"),
            "simulator.rate_hz must be >= 250, got 100.0",
        ),
        (
            ("[world]", '[global_planner]\nplanner = "prm"\n[world]'),
            "global_planner.planner must be one of rrt, kpiece, est, got 'prm'",
        ),
        (
            ("[world]", "[global_planner]\ncontrol_duration_s = [3.0, 1.0]\n[world]"),
            "global_planner.control_duration_s must be [min, max] with min <= max",
        ),
        (
            ("[world]", '[estimator]\nparameters = ["m", "mass"]\n[world]'),
            "estimator.parameters[1] must be one of m, cx, cy, cz, Ixx",
        ),
        (
            ("[world]", '[estimator]\nparameters = ["m", "m"]\n[world]'),
            "estimator.parameters must be distinct",
        ),
        (
            ("[world]", '[estimator]\nparameters = ["m", "Ixx"]\n[world]'),
            "estimator.parameters[1] must be one of m, cx, cy, Izz, got 'Ixx'",
        ),
        (
            ("[world]", "[estimator]\nprior_std = { Ixx = 0.1 }\n[world]"),
            "estimator.prior_std.Ixx is not estimated (estimated: m, cx, cy, Izz)",
        ),
        (
            ("[world]", '[local_planner.gamma]\nkind = "step"\ncutoff = 0.1\n[world]'),
            "local_planner.gamma.cutoff does not apply here (allowed: kind, gamma0, levels)",
        ),
        (
            ("[world]", '[local_planner]\ncriterion = "T"\n[world]'),
            "local_planner.criterion must be one of A, D, E, got 'T'",
        ),
        (
            ("[world]", '[limits]\nflight_mode = "warp"\n[world]'),
            "limits.flight_mode must be one of nominal, difficult, quiet, precision",
        ),
        (
            ("[world]", '[world]\nzone_files = ["missing.json"]'),
            "world.zone_files[0] names no file",
        ),
        (
            ('attachments = ["carriage.urdf"]', r'attachments = ["carriage\u0000.urdf"]'),
            "robot.attachments[0] must be a URDF file name (in urdf/) or a path",
        ),
        (
            ("[world]", r"[world]" "\n" r'zone_files = ["iss\u0000.json"]'),
            "world.zone_files must be a list of paths",
        ),
        (("position_m = [0.5, 0.5]", "positon_m = [0.5, 0.5]"), "goal.position_m is required"),
    ],
)
def test_errors_name_file_key_and_rule(tmp_path, patch, message):
    old, new = patch
    assert old in MINIMAL
    path = write(tmp_path, MINIMAL.replace(old, new, 1))
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    text = str(err.value)
    assert text.startswith(f"{path}: ")
    assert message in text
    assert "\n" not in text


def test_missing_section_and_bad_toml(tmp_path):
    with pytest.raises(ScenarioError, match=r"case\.toml: start is required"):
        load_scenario(write(tmp_path, MINIMAL.replace("[start]\nposition_m = [0.0, 0.0]\n", "")))
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(write(tmp_path, "mode = ", "bad.toml"))
    with pytest.raises(ScenarioError, match="scenario file not found"):
        load_scenario(tmp_path / "none.toml")


@pytest.mark.parametrize(
    "override, key",
    [
        ("simulator.sensors.rate_hz=2.2e-309", "simulator.rate_hz"),
        ("controller.rate_hz=2.2e-309", "controller.rate_hz"),
    ],
)
def test_a_vanishing_rate_is_one_clear_error(override, key):
    """A subnormal rate makes the step ratio infinite: refused, not an OverflowError."""
    with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
        load_scenario("granite_short", [override])


def test_a_copied_iss_scenario_finds_the_shipped_nasa_zones(tmp_path):
    """A scenario copied elsewhere keeps `zones/...`: the shipped zone files are found."""
    from rattle6d.resources import scenarios_dir

    copy = tmp_path / "my_route.toml"
    copy.write_text((scenarios_dir() / "iss_jpm_cargo.toml").read_text())
    shipped = load_scenario("iss_jpm_cargo")
    mine = load_scenario(copy)
    assert len(mine.world.keep_in) == len(shipped.world.keep_in) > 10
    assert mine.world.keep_out == shipped.world.keep_out
