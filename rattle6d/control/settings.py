"""Settings of the tracking NMPC (frozen), and the adapter from a scenario.

Defaults: 10 Hz, N = 20 stages of 0.1 s (paper: NMPC at 10 Hz, FACTS.md), input box
of the RATTLE authors' NMPC (|F| <= 0.35 N, |tau| <= 0.035 N m per axis, FACTS.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rattle6d.exceptions import Rattle6dError
from rattle6d.model.mode import ModeSpec, mode_spec


class ControlSettingsError(Rattle6dError):
    """A controller setting is out of its allowed range."""


@dataclass(frozen=True)
class CostWeights:
    """Diagonal tracking weights by state / input group (tangent-space errors).

    Attributes:
        position: Weight of the position error [1/m^2].
        attitude: Weight of the attitude error (tangent vector, yaw in 3-DOF) [1/rad^2].
        velocity: Weight of the body-velocity error [s^2/m^2].
        angular_velocity: Weight of the body angular-rate error [s^2/rad^2].
        force: Weight of the force deviation from ``u_ref`` [1/N^2].
        torque: Weight of the torque deviation from ``u_ref`` [1/(N m)^2].
        terminal: Multiplier of the state weights at the last stage.
    """

    position: float = 1e4
    attitude: float = 1e4
    velocity: float = 1e3
    angular_velocity: float = 1e3
    force: float = 1.0
    torque: float = 100.0
    terminal: float = 10.0

    def state_diagonal(self, mode: ModeSpec) -> np.ndarray:
        """Diagonal of Q in the tangent layout of ``mode`` (12 or 6 entries)."""
        mode = mode_spec(mode)
        return np.concatenate(
            [
                mode.axis_values(self.position, self.attitude),
                mode.axis_values(self.velocity, self.angular_velocity),
            ]
        )

    def input_diagonal(self, mode: ModeSpec) -> np.ndarray:
        """Diagonal of R in the input layout of ``mode`` (6 or 3 entries)."""
        mode = mode_spec(mode)
        return mode.axis_values(self.force, self.torque)


@dataclass(frozen=True)
class NmpcSettings:
    """Tracking NMPC settings.

    Attributes:
        horizon_steps: Number of stages N.
        dt_s: Stage length [s]; also the control period.
        weights: Tracking weights (Q, R, terminal multiplier).
        force_limit_N: Force bound per body axis (symmetric box) [N].
        torque_limit_Nm: Torque bound per body axis (symmetric box) [N m].
        max_qp_iterations: Cap on ProxQP iterations per step.
        qp_eps_abs: ProxQP absolute tolerance.
        time_budget_s: A step taking longer than this is discarded (fallback "late").
        max_shifted_fallback_steps: Consecutive fallback steps served from the shifted
            previous input sequence before the braking law takes over.
        braking_speed_mps: Speed at which the braking law saturates the force [m/s].
        braking_rate_radps: Angular rate at which it saturates the torque [rad/s].
        compile: Generate C for the stage Functions and compile it with gcc (cached);
            without a compiler the CasADi virtual machine is used.
        single_blas_thread: Hold OpenBLAS to one thread during each step
            (:mod:`rattle6d.control.blas_threads`); its previous setting is restored.
    """

    horizon_steps: int = 20
    dt_s: float = 0.1
    weights: CostWeights = field(default_factory=CostWeights)
    force_limit_N: tuple[float, float, float] = (0.35, 0.35, 0.35)
    torque_limit_Nm: tuple[float, float, float] = (0.035, 0.035, 0.035)
    max_qp_iterations: int = 200
    qp_eps_abs: float = 1e-7
    time_budget_s: float = 0.05
    max_shifted_fallback_steps: int = 5
    braking_speed_mps: float = 0.02
    braking_rate_radps: float = 0.02
    compile: bool = True
    single_blas_thread: bool = True

    def __post_init__(self) -> None:
        if int(self.horizon_steps) != self.horizon_steps or self.horizon_steps < 1:
            raise ControlSettingsError(
                f"horizon_steps must be a positive integer, got {self.horizon_steps!r}"
            )
        for name in (
            "dt_s",
            "time_budget_s",
            "qp_eps_abs",
            "braking_speed_mps",
            "braking_rate_radps",
        ):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ControlSettingsError(f"{name} must be finite and > 0, got {value!r}")
        for name in ("force_limit_N", "torque_limit_Nm"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (3,) or not np.all(np.isfinite(value)) or np.any(value <= 0):
                raise ControlSettingsError(
                    f"{name} must be three finite bounds > 0 (one per body axis), got {value}"
                )
        if self.max_qp_iterations < 1 or self.max_shifted_fallback_steps < 0:
            raise ControlSettingsError(
                "max_qp_iterations must be >= 1 and max_shifted_fallback_steps >= 0"
            )

    def input_bound(self, mode: ModeSpec) -> np.ndarray:
        """Symmetric input bound ``u_max`` (``-u_max <= u <= u_max``) for ``mode``."""
        mode = mode_spec(mode)
        return mode.wrench(self.force_limit_N, self.torque_limit_Nm)


def nmpc_settings_from_scenario(controller, limits, **overrides) -> NmpcSettings:
    """Build :class:`NmpcSettings` from a scenario's ``[controller]`` and ``[limits]``.

    Args:
        controller: The scenario's controller section (``horizon_steps``, ``dt_s``,
            ``rate_hz``, ``weights`` with ``position``, ``velocity``, ``attitude``,
            ``angular_velocity``, ``force``, ``torque``, ``terminal``).
        limits: The scenario's limits section (``force_body_N``, ``torque_body_Nm``).
        **overrides: Any further :class:`NmpcSettings` field.

    Returns:
        The controller settings; the control period is ``1 / rate_hz`` when the
        section gives a rate different from ``1 / dt_s``: the stage length stays ``dt_s``.
    """
    w = controller.weights
    weights = CostWeights(
        position=w.position,
        attitude=w.attitude,
        velocity=w.velocity,
        angular_velocity=w.angular_velocity,
        force=w.force,
        torque=w.torque,
        terminal=w.terminal,
    )
    kwargs = dict(
        horizon_steps=controller.horizon_steps,
        dt_s=controller.dt_s,
        weights=weights,
        force_limit_N=tuple(limits.force_body_N),
        torque_limit_Nm=tuple(limits.torque_body_Nm),
        time_budget_s=0.5 / controller.rate_hz,
    )
    kwargs.update(overrides)
    return NmpcSettings(**kwargs)
