r"""Fisher information of the inertial parameters along a trajectory (CasADi).

Paper eqs. (4)-(5) ("Calculation of Fisher Information"): with the noise-free
parameter model and Gaussian measurement noise :math:`\Sigma`, the FIM over
:math:`t_0 .. t_N` is

.. math::
    F = F_{prior} + \sum_{k=1}^{N} S_k^T H^T \Sigma^{-1} H S_k, \qquad
    S_{k+1} = A_k S_k + G_k,\ S_0 = 0,

with :math:`S_k = \partial \nu_k / \partial \eta` the sensitivity of the twist to
the parameters, propagated through the discrete dynamics
(:mod:`~rattle6d.estimation.twist_model`: :math:`A = \partial\phi/\partial\nu`,
:math:`G = \partial\phi/\partial\eta`), and :math:`H = I` on the measured twist
(the twist does not depend on the pose, so the twist rows of the full state's
sensitivity are exactly this recursion; pose rows would add only integrals of
it). The inverse of ``F`` is the Cramér-Rao lower bound (:mod:`.crlb`).

API for the local planner — everything is CasADi, symbolic or numeric:

* ``FisherModel(coordinates, twist_noise_std)`` builds once:
  ``sensitivity_step(v, u, eta, dt, S) -> S_next`` (``S``: nv x p),
  ``stage_information(S) -> S^T H^T Sigma^-1 H S`` (p x p),
  ``stage(v, u, eta, dt, S, F) -> (S_next, F_next)`` (both at once, for
  stage-structured OCPs where ``S`` and ``F`` are augmented stage states).
  Call them on ``SX``/``MX`` to embed them in an NLP; ``eta`` is the parameter
  coordinate vector of :class:`~.coordinates.ParameterCoordinates` (the filter's),
  so ``F`` is directly comparable to the EKF covariance.
* ``FisherModel.trajectory_function(N)``: ``(V (nv x N+1), U (nu x N), eta, dt,
  F_prior) -> F`` for a whole trajectory, linearised along the given twists
  ``V`` (planned or executed); cached per ``N``.
* :func:`fisher_information` — numeric wrapper over a trajectory of any length.
* :func:`twist_of_states` — the twist rows of rattle6d state trajectories
  (``x[7:13]`` ISS, ``x[3:6]`` granite).
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from rattle6d.dynamics.integrators import rk4
from rattle6d.dynamics.twist import twist_rate_expr
from rattle6d.estimation.coordinates import ParameterCoordinates
from rattle6d.estimation.twist_model import TwistModel
from rattle6d.exceptions import EstimationError
from rattle6d.model.mode import ModeSpec, mode_spec


def twist_of_states(mode: ModeSpec | str, states: np.ndarray) -> np.ndarray:
    """Twist rows (nv x N) of states given as columns (nx x N) or rows (N x nx)."""
    mode = mode_spec(mode)
    states = np.asarray(states, dtype=float)
    if states.shape[0] != mode.nx and states.ndim == 2 and states.shape[1] == mode.nx:
        states = states.T
    return states[mode.twist]


class FisherModel:
    """Stage-wise CasADi building blocks of the FIM.

    Args:
        coordinates: Parameter coordinates ``eta`` (mode and estimated subset).
        twist_noise_std: Std of the measured twist per component (length nv), or a
            pair ``(linear, angular)``.
        twist_model: Reuse an existing :class:`TwistModel` of the same coordinates.
    """

    def __init__(
        self,
        coordinates: ParameterCoordinates,
        twist_noise_std: Sequence[float],
        twist_model: TwistModel | None = None,
    ):
        self.coordinates = coordinates
        self.model = twist_model or TwistModel(coordinates)
        nv, p = self.model.nv, coordinates.size
        self.nv, self.np_, self.nu = nv, p, self.model.nu
        std = np.asarray(twist_noise_std, dtype=float).ravel()
        if std.shape[0] == 2:
            std = coordinates.mode.axis_values(std[0], std[1])
        if std.shape[0] != nv or not np.all(std > 0):
            raise EstimationError(f"twist_noise_std needs {nv} positive entries, got {std}")
        self.twist_noise_std = std
        weight = ca.DM(1.0 / std**2)

        v = ca.SX.sym("v", nv)
        u = ca.SX.sym("u", self.nu)
        eta = ca.SX.sym("eta", p)
        dt = ca.SX.sym("dt")
        sens = ca.SX.sym("S", nv, p)
        info = ca.SX.sym("F", p, p)
        named = coordinates.to_named_fn(eta)

        v_next = rk4(lambda vv: twist_rate_expr(coordinates.mode, vv, u, named), v, dt)
        # Directional derivatives: S_next = A S + G without forming A and G separately.
        s_next = ca.jtimes(v_next, v, sens) + ca.jacobian(v_next, eta)
        s_sym = ca.SX.sym("S", nv, p)
        stage_info = s_sym.T @ ca.diag(weight) @ s_sym
        self.sensitivity_step = ca.Function(
            "sensitivity_step",
            [v, u, eta, dt, sens],
            [ca.densify(s_next)],
            ["v", "u", "eta", "dt", "S"],
            ["S_next"],
        )
        self.stage_information = ca.Function(
            "stage_information", [s_sym], [ca.densify(stage_info)], ["S"], ["F_k"]
        )
        self.stage = ca.Function(
            "fim_stage",
            [v, u, eta, dt, sens, info],
            [ca.densify(s_next), ca.densify(info + self.stage_information(s_next))],
            ["v", "u", "eta", "dt", "S", "F"],
            ["S_next", "F_next"],
        )
        self._trajectory_functions: dict[int, ca.Function] = {}

    def fim_expr(self, twists, wrenches, eta, dt, prior_information=None):
        """Symbolic FIM of a trajectory (any CasADi type).

        Args:
            twists: ``nv x (N+1)`` linearisation twists (``V[:, k]`` at stage k).
            wrenches: ``nu x N`` wrenches held over each step.
            eta: Parameter coordinates (``p``).
            dt: Step [s] (scalar).
            prior_information: ``p x p`` prior information (default zero).
        """
        n = wrenches.shape[1]
        sens = ca.DM.zeros(self.nv, self.np_)
        info = ca.DM.zeros(self.np_, self.np_) if prior_information is None else prior_information
        for k in range(n):
            sens, info = self.stage(twists[:, k], wrenches[:, k], eta, dt, sens, info)
        return info

    def trajectory_function(self, n_steps: int) -> ca.Function:
        """``(V, U, eta, dt, F_prior) -> F`` for ``n_steps`` stages (built once per N)."""
        if n_steps not in self._trajectory_functions:
            twists = ca.MX.sym("V", self.nv, n_steps + 1)
            wrenches = ca.MX.sym("U", self.nu, n_steps)
            eta = ca.MX.sym("eta", self.np_)
            dt = ca.MX.sym("dt")
            prior = ca.MX.sym("F_prior", self.np_, self.np_)
            info = self.fim_expr(twists, wrenches, eta, dt, prior)
            self._trajectory_functions[n_steps] = ca.Function(
                f"fim_{n_steps}",
                [twists, wrenches, eta, dt, prior],
                [info],
                ["V", "U", "eta", "dt", "F_prior"],
                ["F"],
            )
        return self._trajectory_functions[n_steps]


def fisher_information(
    model: FisherModel,
    twists: np.ndarray,
    wrenches: np.ndarray,
    eta: np.ndarray,
    dt_s: float | np.ndarray,
    prior_information: np.ndarray | None = None,
    initial_twist_information: np.ndarray | None = None,
) -> np.ndarray:
    r"""Numeric FIM along a trajectory of any length (loop over ``model.stage``).

    Args:
        model: The FIM building blocks.
        twists: ``nv x (N+1)`` twists (e.g. the executed or planned trajectory).
        wrenches: ``nu x N`` wrenches.
        eta: Parameter coordinates to evaluate at (e.g. the truth or the estimate).
        dt_s: Step (scalar) or per-step array of length N [s].
        prior_information: Optional ``p x p`` prior information.
        initial_twist_information: If given (``nv x nv``), the initial twist is an
            unknown nuisance with this prior information (as in the EKF, which
            starts from a measured twist); the result is then the parameters' block
            of the joint information after eliminating it (Schur complement),
            :math:`F_{\eta\eta} - F_{\eta\nu_0} F_{\nu_0\nu_0}^{-1} F_{\nu_0\eta}`.
            The measurement at ``k = 0`` is counted.

    Returns:
        The ``p x p`` FIM (symmetric).
    """
    twists = np.asarray(twists, dtype=float)
    wrenches = np.asarray(wrenches, dtype=float)
    n = wrenches.shape[1]
    if twists.shape != (model.nv, n + 1) or wrenches.shape[0] != model.nu:
        raise EstimationError(
            f"need twists {model.nv} x (N+1) and wrenches {model.nu} x N, got "
            f"{twists.shape} and {wrenches.shape}"
        )
    dts = np.broadcast_to(np.asarray(dt_s, dtype=float), (n,))
    if initial_twist_information is not None:
        return _fim_with_initial_twist(
            model,
            twists,
            wrenches,
            eta,
            dts,
            prior_information,
            np.asarray(initial_twist_information, dtype=float),
        )
    sens = np.zeros((model.nv, model.np_))
    info = (
        np.zeros((model.np_, model.np_))
        if prior_information is None
        else np.array(prior_information, dtype=float)
    )
    step = model.sensitivity_step
    weight = 1.0 / model.twist_noise_std**2
    for k in range(n):
        sens = np.asarray(step(twists[:, k], wrenches[:, k], eta, dts[k], sens))
        info += (sens.T * weight) @ sens
    return 0.5 * (info + info.T)


def _fim_with_initial_twist(model, twists, wrenches, eta, dts, prior, info_v0):
    nv, p = model.nv, model.np_
    weight = 1.0 / model.twist_noise_std**2
    sens = np.hstack([np.eye(nv), np.zeros((nv, p))])  # d nu_k / d [nu_0, eta]
    info = np.zeros((nv + p, nv + p))
    info[:nv, :nv] = info_v0
    if prior is not None:
        info[nv:, nv:] += prior
    info += (sens.T * weight) @ sens
    for k in range(wrenches.shape[1]):
        _, a, _, g = model.model.jacobians(twists[:, k], wrenches[:, k], eta, dts[k])
        sens = a @ sens
        sens[:, nv:] += g
        info += (sens.T * weight) @ sens
    info = 0.5 * (info + info.T)
    f_vv, f_ve, f_ee = info[:nv, :nv], info[:nv, nv:], info[nv:, nv:]
    return f_ee - f_ve.T @ np.linalg.solve(f_vv, f_ve)
