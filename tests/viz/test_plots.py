"""PNG figures: valid, sensibly sized, not blank, written atomically; footprint geometry."""

from __future__ import annotations

import math

import matplotlib.image as mpimg
import numpy as np
import pinocchio as pin
import pytest
from matplotlib.figure import Figure

from rattle6d.viz import VizError, plot_comparison, plot_estimates, plot_trajectory
from rattle6d.viz.footprint import (
    body_poses,
    convex_hull_2d,
    obstacle_footprint_xy,
    payload_part_names,
    robot_footprints_xy,
)
from rattle6d.viz.plots import parameter_label
from rattle6d.world.geometry import (
    BoxObstacle,
    CylinderObstacle,
    EllipsoidObstacle,
    SphereObstacle,
)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _check_png(path, min_w=500, min_h=300) -> np.ndarray:
    assert path.read_bytes()[:8] == PNG_MAGIC
    img = mpimg.imread(path)
    h, w = img.shape[:2]
    assert w >= min_w and h >= min_h, (w, h)
    assert w <= 4000 and h <= 4000, (w, h)
    assert img[..., :3].std() > 0.05  # something drawn, not a blank canvas
    return img


def _area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


@pytest.mark.parametrize("case", ["granite_case", "iss_case"])
def test_estimates_png(case, request, tmp_path):
    _, _, log = request.getfixturevalue(case)
    path = plot_estimates(log, tmp_path / "estimates.png")
    _check_png(path, min_w=700)
    assert [p.name for p in tmp_path.iterdir()] == ["estimates.png"]


@pytest.mark.parametrize("case", ["granite_case", "iss_case"])
def test_trajectory_png(case, request, tmp_path):
    scenario, robot, log = request.getfixturevalue(case)
    _check_png(plot_trajectory(log, scenario, robot, tmp_path / "traj.png"), min_w=600)


def _result(i: int, factor: float, reached: bool = True) -> dict:
    return {
        "theta_std": {
            "m": 1.0 * factor + 0.1 * i,
            "cx": 0.002 * factor,
            "cy": 0.0017 * factor,
            "Izz": 0.02 * factor,
        },
        "theta_est": {"m": 31.0 + 0.2 * i, "cx": 0.001, "cy": -0.11, "Izz": 0.95},
        "theta_true": {"m": 31.368, "cx": 0.0, "cy": -0.1147, "Izz": 0.9818},
        "time_to_goal_s": 80.0 + i if reached else None,
        "fuel_Ns": 12.0 + i,
    }


def test_comparison_png_with_a_run_that_missed_the_goal(tmp_path):
    info = [_result(i, 1.0) for i in range(3)]
    nominal = [_result(0, 2.5, reached=False)] + [_result(i, 2.5) for i in (1, 2)]
    _check_png(plot_comparison(info, nominal, tmp_path / "compare.png"), min_w=700)
    _check_png(plot_comparison(info, [], tmp_path / "only_info.png"), min_w=500)


def test_comparison_rejects_empty_and_malformed(tmp_path):
    with pytest.raises(VizError, match="at least one result"):
        plot_comparison([], [], tmp_path / "x.png")
    with pytest.raises(VizError, match="theta_std"):
        plot_comparison([{"fuel_Ns": 1.0}], [], tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


def test_failed_savefig_leaves_no_png(granite_case, tmp_path, monkeypatch):
    _, _, log = granite_case

    def broken(self, f, **kw):
        f.write(b"\x89PNG half")
        raise RuntimeError("renderer died")

    monkeypatch.setattr(Figure, "savefig", broken)
    with pytest.raises(RuntimeError, match="renderer died"):
        plot_estimates(log, tmp_path / "estimates.png")
    assert list(tmp_path.iterdir()) == []


def test_labels_carry_si_units():
    assert parameter_label("m") == "m [kg]"
    assert parameter_label("cy") == "cy [m]"
    assert parameter_label("Izz") == "Izz [kg m$^2$]"
    assert parameter_label("mcx") == "mcx [kg m]"


# -- footprint geometry --------------------------------------------------------------------


def test_rotated_box_footprint_is_the_rotated_rectangle():
    yaw = 0.7
    obs = BoxObstacle((0.3, -0.2, 0.0), (0.0, 0.0, yaw), (0.4, 0.1, 2.0))
    poly = obstacle_footprint_xy(obs)
    assert len(poly) == 4
    assert _area(poly) == pytest.approx(0.04, rel=1e-12)
    corner = np.array([0.3, -0.2]) + np.array(
        [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    ) @ [0.2, 0.05]
    assert np.min(np.linalg.norm(poly - corner, axis=1)) < 1e-12


def test_ellipsoid_and_cylinder_footprints_match_analytic_areas():
    sph = obstacle_footprint_xy(SphereObstacle((0, 0, 0), (0, 0, 0), 0.2))
    assert np.allclose(np.linalg.norm(sph, axis=1), 0.2)
    ell = obstacle_footprint_xy(
        EllipsoidObstacle((1.0, 2.0, 0.0), (0.0, 0.0, 0.4), (0.3, 0.1, 1.0))
    )
    n = len(ell)  # inscribed polygon of an ellipse: area pi a b sin(2pi/n) n / (2 pi)
    assert _area(ell) == pytest.approx(
        math.pi * 0.03 * n * math.sin(2 * math.pi / n) / (2 * math.pi), rel=1e-9
    )
    # A cylinder lying along x (pitch 90 deg): footprint is its 2r x L rectangle.
    cyl = obstacle_footprint_xy(CylinderObstacle((0, 0, 0), (0.0, math.pi / 2, 0.0), 0.05, 0.8))
    assert np.ptp(cyl[:, 0]) == pytest.approx(0.8, abs=1e-9)
    assert np.ptp(cyl[:, 1]) == pytest.approx(0.1, abs=1e-3)


def test_convex_hull_drops_interior_points():
    rng = np.random.default_rng(3)
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    pts = np.vstack([square, rng.uniform(0.1, 0.9, (50, 2))])
    hull = convex_hull_2d(pts)
    assert {tuple(p) for p in hull} == {tuple(p) for p in square}


def test_body_poses_match_pinocchio(iss_case, granite_case):
    _, _, log = iss_case
    poses = body_poses("iss", log.x_true[::37])
    for x, pose in zip(log.x_true[::37], poses, strict=True):
        ref = pin.XYZQUATToSE3(x[:7])
        assert np.allclose(pose, ref.homogeneous, atol=1e-12)
    _, _, glog = granite_case
    x = glog.x_true[57]
    pose = body_poses("granite", x)[0]
    assert np.allclose(pose[:3, :3], pin.rpy.rpyToMatrix(0.0, 0.0, x[2]), atol=1e-12)
    assert np.allclose(pose[:3, 3], [x[0], x[1], 0.0])
    with pytest.raises(VizError, match="mode must be"):
        body_poses("mars", x)


def test_robot_footprint_stays_inside_bounding_radius(granite_case, iss_case):
    for _scenario, robot, log in (granite_case, iss_case):
        pose = body_poses(log.mode, log.x_true[-1])[0]
        parts = robot_footprints_xy(robot, pose)
        assert len(parts) == len(robot.collision_parts)
        pts = np.vstack([p for _, p in parts])
        dist = np.linalg.norm(pts - pose[:2, 3], axis=1)
        assert dist.max() <= robot.bounding_radius_m + 1e-9
        assert len(payload_part_names(robot)) == 1
