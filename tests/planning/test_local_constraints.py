import numpy as np
import pytest

from rattle6d.exceptions import PlanningError
from rattle6d.planning.local.constraints import (
    BoxKeepIn,
    BoxKeepOut,
    CylinderKeepOut,
    EllipsoidKeepOut,
    constraint_residuals,
    sphere_keep_out,
)


def test_ellipsoid_and_sphere_signs_and_surface():
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90 deg about z
    e = EllipsoidKeepOut([1.0, 2.0, 3.0], [0.5, 0.2, 0.1], rot)
    assert e.value([1.0, 2.0, 3.0]) == pytest.approx(-1.0)
    # first axis of the ellipsoid points along world y
    assert e.value([1.0, 2.5, 3.0]) == pytest.approx(0.0, abs=1e-12)
    assert e.value([1.5, 2.0, 3.0]) > 0 and e.value([1.19, 2.0, 3.0]) < 0
    s = sphere_keep_out([0.0, 0.0], 0.3)
    assert s.dim == 2 and s.value([0.3, 0.0]) == pytest.approx(0.0)


def test_box_keep_out_encloses_box_and_keep_in_faces():
    box = BoxKeepOut([1.0, -1.0, 0.0], [0.0, 1.0, 2.0])  # unordered corners
    rng = np.random.default_rng(0)
    inside = rng.uniform([0, -1, 0], [1, 1, 2], size=(200, 3))
    assert max(box.value(p) for p in inside) < 0
    assert box.value([3.0, 0.0, 1.0]) > 0
    keep_in = BoxKeepIn([-0.8, -0.8], [0.8, 0.8])
    assert keep_in.value([0.0, 0.7]) == pytest.approx(0.1)
    assert keep_in.value([0.9, 0.0]) == pytest.approx(-0.1)


def test_cylinder_keep_out():
    c = CylinderKeepOut([0.0, 0.0, 0.0], 0.2, half_length_m=0.5, axis=[1.0, 0.0, 0.0])
    assert c.value([0.0, 0.0, 0.0]) == pytest.approx(-1.0)
    assert c.value([0.4, 0.15, 0.0]) < 0  # inside the finite cylinder
    assert c.value([0.0, 0.25, 0.0]) > 0 and c.value([0.7, 0.0, 0.0]) > 0
    disc = CylinderKeepOut([1.0, 1.0], 0.5)
    assert constraint_residuals([disc], [1.0, 1.6])[0] > 0


def test_bad_constraints_raise():
    with pytest.raises(PlanningError, match="radii"):
        EllipsoidKeepOut([0, 0], [0.1, -1])
    with pytest.raises(PlanningError, match="upper > lower"):
        BoxKeepIn([0, 0], [0, 1])
