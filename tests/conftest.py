"""Shared fixtures: the shipped robots, built once per session."""

from __future__ import annotations

import signal

import pytest

from rattle6d.model.robot import load_robot
from rattle6d.model.spec import URDF_DIR, RobotSpec

GRANITE_PAYLOAD = RobotSpec(
    mode="granite",
    attachments=(URDF_DIR / "carriage.urdf", URDF_DIR / "granite_payload.urdf"),
    payload=1,
)
ISS_CARGO = RobotSpec(mode="iss", attachments=(URDF_DIR / "cargo_bag.urdf",), payload=0)


@pytest.fixture(scope="session")
def granite_robot():
    return load_robot(GRANITE_PAYLOAD)


@pytest.fixture(scope="session")
def iss_robot():
    return load_robot(ISS_CARGO)


@pytest.fixture(scope="session", autouse=True)
def interruptible():
    """Ctrl-C as a terminal delivers it, also when the suite runs as a background job.

    A shell starts background jobs with SIGINT ignored, and Python then keeps it
    ignored; the interrupt tests need Python's own handler (inherited as the
    default action by the processes they start).
    """
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
