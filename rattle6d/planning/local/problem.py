"""The checked inputs of one local replan (what every solve of it shares)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rattle6d.exceptions import PlanningError
from rattle6d.model.mode import ModeSpec


class InvalidProblem(PlanningError):
    """A replan's inputs are unusable (the planner answers with a fallback plan)."""


@dataclass(frozen=True, eq=False)
class LocalProblem:
    """Start, waypoint, estimate and information of one replan, checked.

    Attributes:
        x_start: Current state (nx).
        waypoint: Target state (nx), quaternion in the start's hemisphere.
        eta: Parameter estimate in the planner's coordinates.
        named: The same as named parameters.
        prior: Estimator information (symmetrised, positive definite).
        gamma: Information weight (>= 0).
        weights: Criterion weight per parameter.
        scale: Prior std floored (the information's scaling).
        u_max: Input bound of this replan (symmetric, per input).
    """

    x_start: np.ndarray
    waypoint: np.ndarray
    eta: np.ndarray
    named: np.ndarray
    prior: np.ndarray
    gamma: float
    weights: np.ndarray
    scale: np.ndarray
    u_max: np.ndarray


def local_problem(
    mode: ModeSpec,
    x_start,
    waypoint,
    parameters,
    prior_information,
    gamma: float,
    weights,
    *,
    named_of: Callable[[np.ndarray], np.ndarray],
    default_weights: Callable[[np.ndarray], np.ndarray],
    std_floor: np.ndarray,
    input_bound: Callable[[float], np.ndarray],
) -> LocalProblem:
    """Check a replan's inputs; ``input_bound(mass_kg)`` gives the replan's input bound.

    Raises:
        InvalidProblem: Wrong size, non-finite, non-physical or not positive definite.
    """
    nx, ne = mode.nx, std_floor.shape[0]
    x_start = np.asarray(x_start, dtype=float).ravel()
    waypoint = np.asarray(waypoint, dtype=float).ravel()
    eta = np.asarray(parameters, dtype=float).ravel()
    prior = np.asarray(prior_information, dtype=float)
    if x_start.shape != (nx,) or not np.all(np.isfinite(x_start)):
        raise InvalidProblem(f"x_start must be {nx} finite values")
    if waypoint.shape != (nx,) or not np.all(np.isfinite(waypoint)):
        raise InvalidProblem(f"waypoint must be {nx} finite values")
    if eta.shape != (ne,) or not np.all(np.isfinite(eta)):
        raise InvalidProblem(f"parameters must be {ne} finite values; got {eta}")
    named = named_of(eta)
    if not (named[0] > 0 and np.all(np.isfinite(named))):
        raise InvalidProblem(f"parameters are not a physical body: {named}")
    if prior.shape != (ne, ne) or not np.all(np.isfinite(prior)):
        raise InvalidProblem(f"prior_information must be a finite {ne}x{ne} matrix")
    prior = 0.5 * (prior + prior.T)
    try:
        np.linalg.cholesky(prior)
    except np.linalg.LinAlgError:
        raise InvalidProblem("prior_information is not positive definite") from None
    if not (np.isfinite(gamma) and gamma >= 0):
        raise InvalidProblem(f"gamma must be finite and >= 0; got {gamma}")
    if not mode.planar:
        waypoint = waypoint.copy()
        waypoint[3:7] /= np.linalg.norm(waypoint[3:7])
        if waypoint[3:7] @ x_start[3:7] < 0:  # same hemisphere as the start
            waypoint[3:7] *= -1
    w = default_weights(prior) if weights is None else np.asarray(weights, float)
    if w.shape != (ne,) or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise InvalidProblem(f"weights must be {ne} finite values >= 0")
    std = np.sqrt(np.diag(np.linalg.inv(prior)))
    scale = np.maximum(std, std_floor)
    u_max = np.asarray(input_bound(float(named[0])), dtype=float)
    return LocalProblem(x_start, waypoint, eta, named, prior, float(gamma), w, scale, u_max)
