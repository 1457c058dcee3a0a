"""Fixtures of the controller tests: dynamics, shared stage Functions, biased estimates."""

from __future__ import annotations

import pytest

from rattle6d.control import TrackingModel
from rattle6d.dynamics import FreeFlyerDynamics

MODES = ("iss", "granite")


@pytest.fixture(scope="session")
def dynamics():
    """One FreeFlyerDynamics per mode (named parametrisation)."""
    return {mode: FreeFlyerDynamics(mode, "named") for mode in MODES}


@pytest.fixture(scope="session")
def tracking_models(dynamics):
    """One TrackingModel per mode, shared by every controller of the session."""
    return {mode: TrackingModel(dynamics[mode]) for mode in MODES}
