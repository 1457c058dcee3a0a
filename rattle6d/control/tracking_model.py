r"""Stage Functions of the tracking OCP: RK4 step, tangent Jacobians, tracking residual.

Built once per (dynamics, compile flag) and shared by every controller on that
dynamics; ``theta`` is a runtime input. The tracking residual of a state ``x``
against a reference ``x_ref`` lives in the tangent space (``ndx`` entries)

.. math::
    r(x, x_{ref}) = \big[p - p_{ref},\ e_R,\ v - v_{ref},\ \omega - \omega_{ref}\big],
    \qquad e_R = 2\,s\,\mathrm{vec}(q_{ref}^{-1} \otimes q),\ s = \mathrm{sign}\,
    \mathrm{w}(q_{ref}^{-1} \otimes q)

(the sign ``s`` flips ``q`` into the reference's hemisphere, so ``q`` and ``-q``
cost the same and the error is bounded, ``|e_R| = 2 \sin(\alpha/2)``). In 3-DOF the
attitude error is the wrapped yaw difference ``atan2(sin(psi - psi_ref), cos(.))``.
``E = d r(x (+) dx, x_ref) / d dx`` at ``dx = 0`` maps the tangent perturbations of
the QP into residual changes (Gauss-Newton).
"""

from __future__ import annotations

import casadi as ca

from rattle6d.codegen import compiled_or_vm
from rattle6d.dynamics.free_flyer import FreeFlyerDynamics, quaternion_multiply
from rattle6d.model.mode import ModeSpec, mode_spec


def tracking_residual_expr(mode: ModeSpec | str, x, x_ref):
    """Tangent-space tracking residual ``r(x, x_ref)`` (CasADi expression)."""
    mode = mode_spec(mode)
    if mode.planar:
        dyaw = x[2] - x_ref[2]
        yaw_err = ca.atan2(ca.sin(dyaw), ca.cos(dyaw))
        return ca.vertcat(x[0:2] - x_ref[0:2], yaw_err, x[3:6] - x_ref[3:6])
    q_ref_inv = ca.vertcat(-x_ref[3:6], x_ref[6])
    rel = quaternion_multiply(q_ref_inv, x[3:7] / ca.norm_2(x[3:7]))
    sign = ca.if_else(rel[3] >= 0, 1, -1)
    return ca.vertcat(x[0:3] - x_ref[0:3], 2 * sign * rel[0:3], x[7:13] - x_ref[7:13])


class TrackingModel:
    """The stage Functions the NMPC evaluates at every step.

    Attributes:
        dynamics: The :class:`~rattle6d.dynamics.FreeFlyerDynamics` it wraps.
        mode: The mode of the dynamics.
        stage: ``(x, u, theta, dt) -> (x_next, A, B)``: ``dynamics.step`` and its
            tangent Jacobians (``dynamics.step_tangent_jacobians``) in one Function.
        residual: ``(x, x_ref) -> (r, E)``.
        residual_sx: The residual as an SX Function (for the converged baseline's NLP).
        compiled: Whether ``stage`` / ``residual`` are compiled C.
    """

    def __init__(self, dynamics: FreeFlyerDynamics, compile: bool = True) -> None:
        self.dynamics = dynamics
        self.mode = dynamics.mode
        nx, nu, ndx = dynamics.nx, dynamics.nu, dynamics.ndx
        x = ca.SX.sym("x", nx)
        u = ca.SX.sym("u", nu)
        theta = ca.SX.sym("theta", dynamics.ntheta)
        dt = ca.SX.sym("dt")
        x_ref = ca.SX.sym("x_ref", nx)
        dx = ca.SX.sym("dx", ndx)
        a, b, _ = dynamics.step_tangent_jacobians(x, u, theta, dt)
        stage = ca.Function(
            "rattle6d_stage",
            [x, u, theta, dt],
            [dynamics.step(x, u, theta, dt), a, b],
            ["x", "u", "theta", "dt"],
            ["x_next", "A", "B"],
        )
        r = tracking_residual_expr(self.mode, x, x_ref)
        r_pert = tracking_residual_expr(self.mode, dynamics.integrate_fn(x, dx), x_ref)
        e = ca.substitute(ca.jacobian(r_pert, dx), dx, ca.DM.zeros(ndx))
        residual = ca.Function(
            "rattle6d_residual", [x, x_ref], [r, ca.densify(e)], ["x", "x_ref"], ["r", "E"]
        )
        self.residual_sx = ca.Function("residual_sx", [x, x_ref], [r])
        self.compiled = False
        if compile:
            name = f"tracking_{self.mode.name}_{dynamics.parametrisation}"
            (stage, residual), self.compiled = compiled_or_vm(name, [stage, residual])
        self.stage = stage
        self.residual = residual
