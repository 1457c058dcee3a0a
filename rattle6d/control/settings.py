"""Settings of the tracking NMPC (scenario section ``[controller]``).

Defaults: 10 Hz, N = 20 stages of 0.1 s (paper: NMPC at 10 Hz). The input box
is the robot's :class:`rattle6d.model.limits.Limits`.
"""

from __future__ import annotations

from dataclasses import dataclass

from rattle6d.dynamics.tracking_weights import TrackingWeights
from rattle6d.settings import Settings, setting


def _default_weights() -> TrackingWeights:
    # Chosen on the closed loop (tools/sweep_nmpc_weights.py, results in
    # tools/results/nmpc_weights.json): on granite_payload (seeds 0-2, info-aware and
    # nominal) these track the local plan to 13.7 mm RMS with 9.9 N s of fuel; 3x
    # stiffer 12.0 mm / 11.9 N s, 10x 12.4 mm / 14.0 N s, 1e4 / 1e3 29.9 mm / 20.3 N s
    # (a stiff NMPC chases the 5 mm/s twist noise); on iss_jpm_cargo 5.0 mm / 19.3 N s
    # against 24.5 mm / 36.5 N s for 1e4 / 1e3.
    w = dict(position=10.0, attitude=1.0, velocity=5.0)
    return TrackingWeights(**w, angular_velocity=1.0, force=1.0, torque=1.0, terminal=100.0)


@dataclass(frozen=True)
class NmpcSettings(Settings):
    """Tracking NMPC settings.

    Attributes:
        rate_hz: Control rate [Hz]: one step per control period.
        horizon_steps: Number of stages N.
        dt_s: Stage length [s].
        weights: Tracking weights (Q, R, terminal multiplier).
        max_qp_iterations: Cap on ProxQP iterations per step.
        qp_eps_abs: ProxQP absolute tolerance.
        time_budget_s: A step taking longer than this is discarded (fallback "late"): a
            safety net, one control period by default (a step is bounded by
            construction: one linearisation, a capped QP, ~1 ms), so a merely slow
            machine flies the same commands; each late step is listed in the summary.
        max_shifted_fallback_steps: Consecutive fallback steps served from the shifted
            previous input sequence before the braking law takes over.
        braking_speed_mps: Speed at which the braking law saturates the force [m/s].
        braking_rate_radps: Angular rate at which it saturates the torque [rad/s].
        compile: Generate C for the stage Functions and compile it with gcc (cached);
            without a compiler the CasADi virtual machine is used.
        single_blas_thread: Hold OpenBLAS to one thread during each step; its previous
            setting is restored.
    """

    rate_hz: float = setting(10.0, gt=0.0, le=1000.0)
    horizon_steps: int = setting(20, ge=1, le=500)
    dt_s: float = setting(0.1, gt=0.0, le=10.0)
    weights: TrackingWeights = setting(factory=_default_weights)
    max_qp_iterations: int = setting(200, ge=1, le=100000)
    qp_eps_abs: float = setting(1e-7, gt=0.0, le=1.0)
    time_budget_s: float = setting(0.1, gt=0.0, le=60.0)
    max_shifted_fallback_steps: int = setting(5, ge=0, le=1000)
    braking_speed_mps: float = setting(0.02, gt=0.0)
    braking_rate_radps: float = setting(0.02, gt=0.0)
    compile: bool = setting(True)
    single_blas_thread: bool = setting(True)

    @property
    def period_s(self) -> float:
        """Control period [s]."""
        return 1.0 / self.rate_hz
