"""Settings of the tracking NMPC (scenario section ``[controller]``).

Defaults: 10 Hz, N = 20 stages of 0.1 s (paper: NMPC at 10 Hz). The input box
is the robot's :class:`rattle6d.model.limits.Limits`.
"""

from __future__ import annotations

from dataclasses import dataclass

from rattle6d.dynamics.tracking_weights import TrackingWeights, authors_weights
from rattle6d.settings import Settings, setting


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
        speed_limit: Keep the predicted speed of every stage at or below
            ``limits.velocity_mps`` (one linearised row per stage: the predicted
            velocity's direction times the velocity, paper eq. (opt)'s state bound);
            a stage already faster than the limit may exceed it by what the
            acceleration limit cannot remove by then. Off: only the wrench is bounded.
        moment_torque_share: Share of each torque bound the moment of the force about
            the estimated centre of mass may take, ``|(c x f)_i| <= share tau_max,i`` at
            every stage (:mod:`rattle6d.control.inequality_rows`); the rest is kept for
            the attitude. ``None`` (default): the force is bounded by its box alone.
    """

    rate_hz: float = setting(10.0, gt=0.0, le=1000.0)
    horizon_steps: int = setting(20, ge=1, le=500)
    dt_s: float = setting(0.1, gt=0.0, le=10.0)
    weights: TrackingWeights = setting(factory=authors_weights)
    max_qp_iterations: int = setting(200, ge=1, le=100000)
    qp_eps_abs: float = setting(1e-7, gt=0.0, le=1.0)
    time_budget_s: float = setting(0.1, gt=0.0, le=60.0)
    max_shifted_fallback_steps: int = setting(5, ge=0, le=1000)
    braking_speed_mps: float = setting(0.02, gt=0.0)
    braking_rate_radps: float = setting(0.02, gt=0.0)
    compile: bool = setting(True)
    single_blas_thread: bool = setting(True)
    speed_limit: bool = setting(True)
    moment_torque_share: float | None = setting(None, gt=0.0, le=1.0, nullable=True)

    @property
    def period_s(self) -> float:
        """Control period [s]."""
        return 1.0 / self.rate_hz
