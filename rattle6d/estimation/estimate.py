"""What the parameter EKF reports: its estimate, its counters, one update's outcome."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from rattle6d.model.mode import NAMES_3DOF, NAMES_6DOF
from rattle6d.model.parameters import InertialParameters


@dataclass
class EkfCounters:
    """What the filter did with its measurements.

    ``reinflations`` counts the re-openings of the parameter covariance the filter
    was told of (payload changes), ``consistency_reinflations`` those its own
    consistency test made, ``relinearisations`` the times it filtered its history
    again, ``bounded_updates`` the updates projected back onto the numerical bound
    of the parameter coordinates.
    """

    predictions: int = 0
    refused_predictions: int = 0
    updates: int = 0
    skipped_missing: int = 0
    rejected_outliers: int = 0
    resynchronised: int = 0
    repaired_covariance: int = 0
    reinflations: int = 0
    consistency_reinflations: int = 0
    relinearisations: int = 0
    bounded_updates: int = 0


@dataclass(frozen=True)
class UpdateReport:
    """Outcome of one measurement update.

    Attributes:
        status: ``"updated"``, ``"initialised"``, ``"missing"``, ``"rejected"`` or
            ``"resynchronised"``.
        innovation: Measured minus predicted twist (NaN if missing).
        nis: Normalised innovation squared (NaN if missing).
        gate: Chi-square gate used.
    """

    status: str
    innovation: np.ndarray
    nis: float
    gate: float


@dataclass(frozen=True, eq=False)
class Estimate:
    """The filter's parameter estimate at one time.

    Attributes:
        time_s: Filter time [s].
        names: Estimated named parameters.
        coordinates: ``eta`` (filter coordinates) and ``covariance`` its covariance.
        named: Full named vector of the mode (NAMES_6DOF or NAMES_3DOF).
        named_std: Delta-method std of ``named`` (0 for parameters not estimated).
        counters: Copy of the filter's counters.
        body_of: The body of a coordinate vector (gives :attr:`parameters`).
    """

    time_s: float
    names: tuple[str, ...]
    coordinates: np.ndarray
    covariance: np.ndarray
    named: np.ndarray
    named_std: np.ndarray
    counters: EkfCounters
    body_of: Callable[[np.ndarray], InertialParameters] = field(repr=False)

    @cached_property
    def parameters(self) -> InertialParameters:
        """The estimated body (always physical), built when first asked for."""
        return self.body_of(self.coordinates)

    def __getstate__(self) -> dict:
        """Pickled with its body, without the builder (which holds compiled Functions)."""
        state = dict(self.__dict__)
        state["parameters"] = self.parameters
        state["body_of"] = None
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)

    def as_dict(self) -> dict[str, tuple[float, float]]:
        """``{name: (value, std)}`` of the estimated parameters."""
        names_all = NAMES_3DOF if len(self.named) == 4 else NAMES_6DOF
        idx = {n: i for i, n in enumerate(names_all)}
        return {n: (float(self.named[idx[n]]), float(self.named_std[idx[n]])) for n in self.names}
