"""What of the estimate the loop hands to the planners and the controller.

The filter's estimate is always a physical body, but a filter can still diverge
(a wrong linearisation, an unmodelled effect): a mass of a million kilograms is
a real body and an absurd model. The loop hands an estimate over only when it is
plausible (:func:`plausible`), and otherwise keeps the last plausible one, so the
planners never plan for a body the robot cannot be.
"""

from __future__ import annotations

import numpy as np

from rattle6d.estimation.estimate import Estimate
from rattle6d.model.parameters import InertialParameters


def plausible(estimate: Estimate, reference: InertialParameters, mass_factor: float | None) -> bool:
    """Whether ``estimate`` may be handed to the planners.

    Args:
        estimate: The filter's estimate.
        reference: The filter's prior body (the initial guess).
        mass_factor: The estimated mass must lie within this factor of the prior's
            either way, and its std below the mass itself (a one-sigma interval
            reaching zero says nothing); none: only finiteness is checked.

    Returns:
        True for a finite estimate inside the range.
    """
    named, std = np.asarray(estimate.named), np.asarray(estimate.named_std)
    if not (np.all(np.isfinite(named)) and np.all(np.isfinite(std))):
        return False
    if mass_factor is None:
        return True
    mass, mass0 = float(estimate.parameters.mass_kg), float(reference.mass_kg)
    return bool(mass0 / mass_factor <= mass <= mass0 * mass_factor and std[0] < mass)


class ModelGuard:
    """Keeps the last plausible estimate and counts the implausible ones.

    Args:
        first: The estimate the loop starts with (the prior's: always kept).
        reference: The filter's prior body.
        mass_factor: See :func:`plausible`.
    """

    def __init__(self, first: Estimate, reference: InertialParameters, mass_factor: float | None):
        self.last = first
        self.reference = reference
        self.mass_factor = mass_factor
        self.refused = 0

    def __call__(self, estimate: Estimate) -> Estimate:
        """``estimate`` if plausible (it becomes the last one), else the last plausible one."""
        if plausible(estimate, self.reference, self.mass_factor):
            self.last = estimate
        else:
            self.refused += 1
        return self.last
