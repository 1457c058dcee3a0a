"""Helpers of the controller tests: references, biased estimates, a pin.aba plant.

The closed-loop tests run on the truth simulator (rattle6d.sim); :class:`AbaPlant`
is the light plant used where the simulator's actuator lag and noise would only
blur an exact check: it integrates ``pin.aba`` of the one-body composite model (arm
locked, payload attached: :func:`rattle6d.model.robot.rigid_body_model`) with
semi-implicit Euler sub-steps on the manifold (``pin.integrate``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from rattle6d.control import NmpcSettings
from rattle6d.dynamics.state import state_from_pin, state_to_pin
from rattle6d.dynamics.tracking_weights import TrackingWeights
from rattle6d.model.limits import Limits
from rattle6d.model.parameters import InertialParameters
from rattle6d.model.robot import rigid_body_model


class AbaPlant:
    """Zero-order-hold plant: body wrench held over ``dt_s``, ``substeps`` Euler steps."""

    def __init__(self, mode: str, parameters: InertialParameters, substeps: int = 20):
        self.mode = mode
        self.model = rigid_body_model(mode, parameters)
        self.data = self.model.createData()
        self.substeps = substeps

    def step(self, x: np.ndarray, u_body: np.ndarray, dt_s: float) -> np.ndarray:
        q, v = state_to_pin(self.mode, x)
        h = dt_s / self.substeps
        for _ in range(self.substeps):
            a = pin.aba(self.model, self.data, q, v, np.asarray(u_body, dtype=float))
            v = v + h * a
            q = pin.integrate(self.model, q, h * v)
        return state_from_pin(self.mode, q, v)


def rest_to_rest_reference(dynamics, theta, x_start, u_peak, dt_s, n_move, n_total):
    """Reference (x_ref (n_total+1, nx), u_ref (n_total, nu)) rolled out on the model.

    Accelerate with ``u_peak`` (body frame) for the first quarter of ``n_move``
    stages, coast, brake with ``-u_peak`` over the last quarter, then zero input up
    to ``n_total``: dynamically consistent everywhere (body-frame forces during a
    rotation leave a residual drift, which the reference then carries on).
    """
    n4 = n_move // 4
    u = np.zeros((n_total, dynamics.nu))
    u[:n4] = u_peak
    u[n_move - n4 : n_move] = -np.asarray(u_peak)
    xs = [np.asarray(x_start, dtype=float)]
    for k in range(n_total):
        xs.append(dynamics.step_numeric(xs[-1], u[k], theta, dt_s))
    return np.array(xs), u


def window(x_ref_full, u_ref_full, k, n):
    """Reference window of ``n`` stages starting at index ``k``."""
    return x_ref_full[k : k + n + 1], u_ref_full[k : k + n]


def biased(parameters: InertialParameters, error: float = 0.2) -> InertialParameters:
    """The estimate the tests give the controller: mass -20 %, CoM x0.8, inertia +20 %."""
    return InertialParameters(
        parameters.mass_kg * (1 - error),
        parameters.com_body_m * (1 - error),
        parameters.inertia_com_kgm2 * (1 + error),
    )


def theta_of(mode: str, parameters: InertialParameters) -> np.ndarray:
    """Parameters in the layout of the named dynamics of ``mode``."""
    return parameters.named() if mode == "iss" else parameters.planar()


def rest_state(mode: str) -> np.ndarray:
    x = np.zeros(13 if mode == "iss" else 6)
    if mode == "iss":
        x[6] = 1.0
    return x


#: Stiff tracking weights for the accuracy checks (the loop's defaults are softer).
STIFF = TrackingWeights(
    position=1e4,
    attitude=1e4,
    velocity=1e3,
    angular_velocity=1e3,
    force=1.0,
    torque=100.0,
    terminal=10.0,
)
#: The RATTLE authors' NMPC input box (|F| <= 0.35 N, |tau| <= 0.035 N m per axis).
LIMITS = Limits(force_body_N=(0.35, 0.35, 0.35), torque_body_Nm=(0.035, 0.035, 0.035))
SHORT = NmpcSettings(horizon_steps=8, time_budget_s=10.0, weights=STIFF)
