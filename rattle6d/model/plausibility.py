r"""Whether an inertial estimate is a body that fits inside the robot.

Positive definiteness and the triangle inequality
(:func:`rattle6d.model.parameters.check_physical`) admit bodies far larger than
the robot: a 15 kg estimate with 146 kg m^2 about one axis passes them, yet needs
its mass spread over a radius of gyration of 3 m. A model like that makes the
NMPC and the local planner ask for torques the real robot turns tens of degrees
with. The robot's mass lies inside its collision geometry, so inside the ball
of radius ``r`` about CM0 that holds every part; a density supported in that
ball exists only if (Wensing, Kim and Slotine, "Linear matrix inequalities for
physically consistent inertial parameter identification", IEEE RA-L 2017, the
ellipsoid condition for a ball)

.. math::
    \operatorname{tr}(\Sigma_O) = \tfrac{1}{2}\operatorname{tr}(I_C) + m\,\|c\|^2
    \;\le\; m\,r^2,

with :math:`\Sigma_O` the second moment of the mass about CM0, :math:`I_C` the
inertia about the CoM and :math:`c` the CoM offset from CM0.
"""

from __future__ import annotations

import numpy as np

from rattle6d.exceptions import ParameterError
from rattle6d.model.parameters import InertialParameters


def second_moment_trace_kgm2(body: InertialParameters) -> float:
    r"""Trace of the mass's second moment about CM0, :math:`\tfrac12 tr(I_C) + m |c|^2` [kg m^2]."""
    c = body.com_body_m
    return float(0.5 * np.trace(body.inertia_com_kgm2) + body.mass_kg * c @ c)


def fits_in_ball(theta_named: np.ndarray, radius_m: float) -> bool:
    """Whether named parameters are a physical body whose mass fits in a ball about CM0.

    Args:
        theta_named: Named parameters, 10 entries (``m, cx, cy, cz, Ixx, Iyy, Izz,
            Ixy, Ixz, Iyz``, inertia about the CoM) or the planar 4 (``m, cx, cy, Izz``).
        radius_m: Radius of the ball about CM0 holding the robot [m] (> 0).

    Returns:
        ``False`` for a non-physical vector or one that needs mass outside the ball.
    """
    theta = np.asarray(theta_named, dtype=float).ravel()
    if not radius_m > 0:
        raise ParameterError(f"ball radius must be > 0 m, got {radius_m!r}")
    if not np.all(np.isfinite(theta)):
        return False
    if theta.shape[0] == 4:  # planar: the mass spread in the disc about CM0
        m, cx, cy, izz = theta
        return bool(m > 0 and izz > 0 and izz + m * (cx * cx + cy * cy) <= m * radius_m**2)
    try:
        body = InertialParameters.from_named(theta)
    except ParameterError:
        return False
    return second_moment_trace_kgm2(body) <= body.mass_kg * radius_m**2
