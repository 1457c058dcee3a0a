r"""Discrete twist dynamics of the composite body in the filter's coordinates.

The body-frame twist of a free rigid body (no gravity: ISS, or the granite table
that carries it) evolves independently of the pose, so the EKF and the FIM need
only the twist block of the discrete dynamics (paper eq. (1)). It is written here
in closed form about the CoM, which is ~10x cheaper than a symbolic 6x6 solve
(the tests prove it equal to :class:`~rattle6d.dynamics.FreeFlyerDynamics`):

.. math::
    \dot\omega = I_{CM}^{-1}\big(\tau_O - c\times f - \omega\times I_{CM}\omega\big),\quad
    a_O = f/m - \dot\omega\times c - \omega\times(\omega\times c),\quad
    \dot v = a_O - \omega\times v,

(:func:`rattle6d.dynamics.twist.twist_rate_expr`; planar: the restriction to
``vx, vy, wz``), integrated by RK4 over one step:

.. math:: \nu_{k+1} = \phi(\nu_k, u_k, \eta, \Delta t), \quad
    A = \partial\phi/\partial\nu,\ B = \partial\phi/\partial u,\ G = \partial\phi/\partial\eta.

Everything is one CasADi Function built once; ``eta`` and ``dt`` are inputs.
The filter inlines the symbolic Jacobians into its compiled prediction
(:mod:`rattle6d.estimation.filter_steps`); they do not depend on the prior
when every parameter is estimated, so one library serves every payload.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from rattle6d.dynamics.integrators import rk4
from rattle6d.dynamics.twist import twist_rate_expr
from rattle6d.estimation.coordinates import ParameterCoordinates


class TwistModel:
    """Symbolic twist step and its Jacobians for one coordinate system.

    Args:
        coordinates: The filter's parameter coordinates (mode and estimated subset).

    Attributes:
        nv: Twist size (6 or 3); ``nu``: wrench size; ``np_``: number of coordinates.
        rate_fn: ``(v, u, eta) -> v_dot``.
        step_fn: ``(v, u, eta, dt) -> v_next`` (RK4).
        jacobians_fn: ``(v, u, eta, dt) -> (v_next, A, B, G)`` (SX, to inline elsewhere).
    """

    def __init__(self, coordinates: ParameterCoordinates):
        mode = coordinates.mode
        self.coordinates = coordinates
        self.mode = mode
        self.nv = self.nu = mode.nv
        self.np_ = coordinates.size
        v = ca.SX.sym("v", self.nv)
        u = ca.SX.sym("u", self.nu)
        eta = ca.SX.sym("eta", self.np_)
        dt = ca.SX.sym("dt")
        named = coordinates.to_named_fn(eta)
        self.rate_fn = ca.Function("twist_rate", [v, u, eta], [twist_rate_expr(mode, v, u, named)])

        v_next = rk4(lambda vv: twist_rate_expr(mode, vv, u, named), v, dt)
        self.step_fn = ca.Function(
            "twist_step", [v, u, eta, dt], [v_next], ["v", "u", "eta", "dt"], ["v_next"]
        )
        # One Jacobian w.r.t. the stacked inputs, split afterwards: ~40 % fewer
        # operations than three separate ones (shared sweeps), plus CSE.
        jac = ca.jacobian(v_next, ca.vertcat(v, u, eta))
        nv, nu = self.nv, self.nu
        blocks = [jac[:, :nv], jac[:, nv : nv + nu], jac[:, nv + nu :]]
        self.jacobians_fn = ca.Function(
            "twist_step_jacobians",
            [v, u, eta, dt],
            [v_next] + [ca.densify(b) for b in blocks],
            ["v", "u", "eta", "dt"],
            ["v_next", "A", "B", "G"],
            {"cse": True},
        )

    def step(self, v: np.ndarray, u: np.ndarray, eta: np.ndarray, dt_s: float) -> np.ndarray:
        """Numeric twist step."""
        return np.asarray(self.step_fn(v, u, eta, dt_s)).ravel()

    def jacobians(self, v, u, eta, dt_s: float):
        """Numeric ``(v_next, A, B, G)`` as numpy arrays."""
        out = self.jacobians_fn(v, u, eta, dt_s)
        return (np.asarray(out[0]).ravel(), *(np.asarray(o) for o in out[1:]))
