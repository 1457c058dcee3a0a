"""The final estimate against the truth: NEES and efficiency against the CRLB of the run."""

from __future__ import annotations

import numpy as np

from rattle6d.estimation.crlb import efficiency, posterior_crlb
from rattle6d.estimation.ekf import ParameterEkf
from rattle6d.loop.trace import LoopTrace
from rattle6d.model.parameters import InertialParameters
from rattle6d.sim.truth import TruthSimulator


def crlb_efficiency(
    ekf: ParameterEkf, truth: TruthSimulator, trace: LoopTrace, prior: InertialParameters
) -> float:
    """tr(P_final) / tr(posterior CRLB) along the executed trajectory (nan if unavailable).

    The bound runs the filter's Riccati recursion on the measured twists and the
    commands (Tichavsky's posterior CRLB, :func:`rattle6d.estimation.crlb.posterior_crlb`),
    so 1 means the filter extracts all the information its noise model allows.
    """
    if len(trace.sensor_t_s) < 2 or truth.events:
        return float("nan")  # no data, or the truth changed: no single bound applies
    try:
        t = np.asarray(trace.sensor_t_s)
        bound = posterior_crlb(
            ekf.mode,
            prior,
            ekf.settings,
            ekf.noise,
            np.asarray(trace.sensor_twist),
            np.asarray(trace.sensor_u)[1:],
            np.diff(t),
            truth.parameters,
        )
        return efficiency(ekf.estimate().covariance, bound, tuple(ekf.names)).total
    except Exception:  # a singular bound: no figure rather than no run
        return float("nan")


def final_nees(ekf: ParameterEkf, truth: TruthSimulator) -> float:
    """NEES of the filter's final estimate against the true parameters (nan if undefined)."""
    try:
        return float(ekf.nees(truth.parameters))
    except Exception:  # a singular covariance: no figure rather than no run
        return float("nan")
