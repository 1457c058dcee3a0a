"""Tracking NMPC: real-time-iteration SQP on ProxQP, and a converged baseline.

Both controllers share one interface (:class:`TrackingController.step`), the
tracking cost and the input box; the parameter estimate is a runtime input.
"""

from rattle6d.control.controller import TrackingController
from rattle6d.control.converged import IpoptController
from rattle6d.control.fallback import braking_input, shift_sequence
from rattle6d.control.result import ControllerStats, ControlStatus, ControlStep
from rattle6d.control.rti import RtiController
from rattle6d.control.settings import NmpcSettings
from rattle6d.control.tracking_model import TrackingModel

__all__ = [
    "ControlStatus",
    "ControlStep",
    "ControllerStats",
    "IpoptController",
    "NmpcSettings",
    "RtiController",
    "TrackingController",
    "TrackingModel",
    "braking_input",
    "shift_sequence",
]
