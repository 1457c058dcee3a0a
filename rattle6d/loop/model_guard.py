"""What of the estimate the loop hands to the planners and the controller.

The filter's estimate is always a physical body, but a filter can still diverge
(a wrong linearisation, an unmodelled effect): a mass of a million kilograms, or
15 kg with 146 kg m^2 about one axis, is a real body and an absurd model (the
second made the NMPC turn the robot 37 deg off its plan into an ISS hatch). The
loop hands an estimate over only when it is plausible (:func:`plausible`: its
mass near the prior's, and all of it inside the ball about CM0 that holds the
robot's parts, :mod:`rattle6d.model.plausibility`), and otherwise keeps the last
plausible one, so the planners never plan for a body the robot cannot be.
"""

from __future__ import annotations

import numpy as np

from rattle6d.collision.pose_sweep import reach_of_parts_m
from rattle6d.estimation.estimate import Estimate
from rattle6d.model.parameters import InertialParameters
from rattle6d.model.plausibility import second_moment_trace_kgm2


def plausible(
    estimate: Estimate,
    reference: InertialParameters,
    mass_factor: float | None,
    ball_radius_m: float | None = None,
) -> bool:
    """Whether ``estimate`` may be handed to the planners.

    Args:
        estimate: The filter's estimate.
        reference: The filter's prior body (the initial guess).
        mass_factor: The estimated mass must lie within this factor of the prior's
            either way, and its std below the mass itself (a one-sigma interval
            reaching zero says nothing), and the body must fit in the ball; none:
            only finiteness is checked.
        ball_radius_m: Radius of the ball about CM0 holding the robot's parts [m]
            (none: no ball test).

    Returns:
        True for a finite estimate inside the range.
    """
    named, std = np.asarray(estimate.named), np.asarray(estimate.named_std)
    if not (np.all(np.isfinite(named)) and np.all(np.isfinite(std))):
        return False
    if mass_factor is None:
        return True
    mass, mass0 = float(estimate.parameters.mass_kg), float(reference.mass_kg)
    if not (mass0 / mass_factor <= mass <= mass0 * mass_factor and std[0] < mass):
        return False
    body = estimate.parameters
    return ball_radius_m is None or second_moment_trace_kgm2(body) <= mass * ball_radius_m**2


class ModelGuard:
    """Keeps the last plausible estimate and counts the implausible ones.

    Args:
        first: The estimate the loop starts with (the prior's: always kept); none for
            a guard that only tests (:meth:`admits`).
        reference: The filter's prior body.
        mass_factor: See :func:`plausible`.
        ball_radius_m: See :func:`plausible`.
    """

    def __init__(
        self,
        first: Estimate | None,
        reference: InertialParameters,
        mass_factor: float | None,
        ball_radius_m: float | None = None,
    ):
        self.last = first
        self.reference = reference
        self.mass_factor = mass_factor
        self.ball_radius_m = ball_radius_m
        self.refused = 0

    @classmethod
    def of_run(cls, components, mass_factor: float | None) -> ModelGuard:
        """The guard of a run: its filter's prior, the ball holding its robot's parts."""
        estimator = components.estimator
        radius = reach_of_parts_m(components.robot.collision_parts)
        return cls(estimator.estimate(), estimator.coordinates.reference, mass_factor, radius)

    def admits(self, estimate: Estimate) -> bool:
        """Whether ``estimate`` is plausible (nothing is remembered or counted)."""
        return plausible(estimate, self.reference, self.mass_factor, self.ball_radius_m)

    def __call__(self, estimate: Estimate) -> Estimate:
        """``estimate`` if plausible (it becomes the last one), else the last plausible one."""
        if self.admits(estimate):
            self.last = estimate
        else:
            self.refused += 1
        return self.last
