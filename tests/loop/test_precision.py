"""Time to precision: targets from the body's own scales, first time a std stays below."""

import math

import numpy as np
import pytest

from rattle6d.loop.precision import precision_targets, time_to_precision


def test_targets_scale_with_mass_gyration_radius_and_inertia():
    truth = {"m": 31.368, "cx": 0.0, "cy": -0.1147, "Izz": 0.9818}
    targets = precision_targets(truth, 0.01)
    assert targets["m"] == pytest.approx(0.31368)
    assert targets["Izz"] == pytest.approx(0.009818)
    radius = math.sqrt(0.9818 / 31.368)  # planar radius of gyration
    assert targets["cx"] == targets["cy"] == pytest.approx(0.01 * radius)


def test_6dof_targets_use_the_mean_principal_inertia_for_products_too():
    truth = {"m": 10.0, "cx": 0.1, "cy": 0, "cz": 0, "Ixx": 0.1, "Iyy": 0.2, "Izz": 0.3}
    truth |= {"Ixy": 0.01, "Ixz": 0.0, "Iyz": 0.0}
    targets = precision_targets(truth, 0.1)
    assert targets["Ixy"] == targets["Ixx"] == targets["Izz"] == pytest.approx(0.02)
    assert targets["cz"] == pytest.approx(0.1 * math.sqrt(0.2 / 10.0))


def test_time_is_the_first_sample_after_the_last_one_above_the_target():
    t = np.arange(6) * 0.5
    std = np.array([[4, 1], [2, 1], [0.9, 1], [1.1, 1], [0.8, 1], [0.7, 2]], dtype=float)
    out = time_to_precision(t, std, ("a", "b"), {"a": 1.0, "b": 1.5})
    assert out["a"] == 2.0  # below at 1.0 s, back above at 1.5 s, below for good from 2.0 s
    assert out["b"] is None  # above at the end


def test_nan_counts_as_not_precise_and_always_below_is_the_first_time():
    t = np.array([1.0, 2.0, 3.0])
    std = np.array([[0.1, np.nan], [0.1, 0.1], [0.1, 0.1]])
    out = time_to_precision(t, std, ("a", "b"), {"a": 1.0, "b": 1.0})
    assert out == {"a": 1.0, "b": 2.0}
