r"""The local planner's stage-structured NLP (paper eq. (6)), built once per formulation.

Multiple shooting on the discrete dynamics with the decision vector ordered by
stage, :math:`w = [z_0, u_0, z_1, u_1, \dots, z_N]`, and every gap constraint
written :math:`z_{k+1} - F_k(z_k, u_k)`, so fatrop's structure detection applies.
Stages ``0..Ni`` carry the augmented state of :mod:`rattle6d.planning.local.model`;
later stages only ``x``. Runtime parameters (one built solver serves every call):

    p = [x_start, x_waypoint, eta, scale, vech F~_prior, w~, pivot_floor, gamma (, vec D, mu)]

with the exact form in scaled parameters (``F~ = diag(s) F diag(s)``,
``w~ = w s^2``; every criterion is invariant under that change of variables).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from rattle6d.model.limits import Limits
from rattle6d.model.mode import ModeSpec
from rattle6d.planning.information import criterion_expr
from rattle6d.planning.local.model import InformationModel, unvech
from rattle6d.planning.local.settings import LocalPlannerSettings
from rattle6d.planning.local.strategy import SolveStrategy


@dataclass
class BuiltNlp:
    """A built solver and the index maps to read its decision vector.

    Attributes:
        solver: CasADi ``nlpsol`` Function.
        formulation: ``exact`` or ``projected``.
        nw, np_: Sizes of the decision and parameter vectors.
        z_index: Per stage, indices of ``z_k`` in ``w``; u_index likewise for ``u_k``.
        lbx, ubx, lbg, ubg: Bounds (numpy).
        build_time_s: Time spent building [s].
        constraint_fn: ``(w, p) -> g`` (expanded), to check an iterate's feasibility.
    """

    solver: ca.Function
    formulation: str
    nw: int
    np_: int
    z_index: list[np.ndarray]
    u_index: list[np.ndarray]
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    build_time_s: float
    constraint_fn: ca.Function | None = None


def _state_error(mode: ModeSpec, x, xg, cfg: LocalPlannerSettings):
    """Weighted squared tracking error of ``x`` to the waypoint ``xg`` (smooth)."""
    w = cfg.weights
    dp = x[mode.position] - xg[mode.position]
    dv = x[mode.velocity] - xg[mode.velocity]
    dw = x[mode.angular_velocity] - xg[mode.angular_velocity]
    if mode.planar:
        att = 2 * (1 - ca.cos(x[2] - xg[2]))  # ~ dyaw^2
    else:
        # xg's quaternion is flipped into x_start's hemisphere by the planner: convex in q,
        # 4 |q - q_g|^2 ~ angle^2 for unit q (1 - (q.q_g)^2 would be concave along q).
        att = 4 * ca.sumsqr(x[3:7] - xg[3:7])
    return (
        w.position * ca.sumsqr(dp)
        + w.attitude * att
        + w.velocity * ca.sumsqr(dv)
        + w.angular_velocity * ca.sumsqr(dw)
    )


def _terminal_region(mode: ModeSpec, x, xg, cfg: LocalPlannerSettings):
    """Terminal constraints ``g`` and bounds: box on position, velocity, attitude."""
    tp, tv = cfg.terminal_position_tol_m, cfg.terminal_velocity_tol_mps
    tw, ta = cfg.terminal_angular_rate_tol_radps, cfg.terminal_attitude_tol_rad
    box = [x[sl] - xg[sl] for sl in (mode.position, mode.velocity, mode.angular_velocity)]
    ub = np.r_[[tp] * mode.n_lin, [tv] * mode.n_lin, [tw] * mode.n_ang]
    if mode.planar:  # 1 - cos(dyaw) <= 1 - cos(tol)
        g = ca.vertcat(*box, 1 - ca.cos(x[2] - xg[2]))
        return g, np.r_[-ub, -np.inf], np.r_[ub, 1 - np.cos(ta)]
    g = ca.vertcat(*box, ca.dot(x[3:7], xg[3:7]))  # q . q_g >= cos(tol / 2)
    return g, np.r_[-ub, np.cos(ta / 2)], np.r_[ub, np.inf]


def _path_constraints(model: InformationModel, x, limits: Limits, constraints):
    """Speed, angular-rate and world constraints of one stage: ``g``, lb, ub."""
    mode = model.mode
    v, w = x[mode.velocity], x[mode.angular_velocity]
    pos = x[mode.position]
    gs = [
        ca.sumsqr(v) / limits.velocity_mps**2 - 1,
        ca.sumsqr(w) / limits.angular_rate_radps**2 - 1,
    ]
    lb, ub = [-np.inf, -np.inf], [0.0, 0.0]
    for c in constraints:
        e = c.expr(pos)
        gs.append(e)
        lb += [0.0] * e.shape[0]
        ub += [np.inf] * e.shape[0]
    return ca.vertcat(*gs), np.array(lb), np.array(ub)


def _information_cost(model, cfg, formulation, z, f_prior_v, weights, floor, mu):
    """Criterion at the last information stage (exact or projected form)."""
    nx, ne = model.nx, model.neta
    if formulation == "exact":
        f_acc = unvech(z[nx:][model.nv * ne :], ne)
        return criterion_expr(unvech(f_prior_v, ne) + f_acc, weights, cfg.criterion, floor)
    gain = z[nx + model.nv * model.nr :]  # relative information gain a_i / mu_i
    return criterion_expr(ca.diag(mu * (1 + gain)), ca.DM.ones(model.nr), cfg.criterion, 1e-6 * mu)


def solver_options(
    cfg: LocalPlannerSettings,
    formulation: str,
    warm: bool,
    max_iter: int | None = None,
    mu_init: float | None = None,
) -> tuple[str, dict]:
    """Name and options of one solver of a formulation (structure options aside).

    Args:
        cfg: Planner settings (solver, tolerances, barrier, bound push).
        formulation: ``exact``, ``projected`` or ``tracking``.
        warm: Interior-point start for warm starts instead of the cold one.
        max_iter: Iteration cap (default ``cfg.max_iter``).
        mu_init: Initial barrier overriding the warm / cold one.
    """
    mu_default, push = (
        (cfg.warm_mu_init, cfg.warm_bound_push) if warm else (cfg.mu_init, cfg.bound_push)
    )
    mu_init = mu_default if mu_init is None else mu_init
    max_iter = cfg.max_iter if max_iter is None else int(max_iter)
    inner = {
        "print_level": 0,
        "max_iter": max_iter,
        "tol": cfg.tol,
        "mu_init": mu_init,
        "bound_push": push,
        "bound_frac": push,
    }
    if cfg.solver == "ipopt":
        inner["sb"] = "yes"
    opts = {"expand": cfg.expand, "print_time": False, cfg.solver: inner}
    name = f"local_{formulation}_{cfg.solver}_{'warm' if warm else 'cold'}_{max_iter}"
    return name, opts


def build_nlp(
    model: InformationModel,
    cfg: LocalPlannerSettings,
    strategy: SolveStrategy,
    limits: Limits,
    formulation: str,
    constraints=(),
    warm: bool = False,
    max_iter: int | None = None,
    mu_init: float | None = None,
) -> BuiltNlp:
    """Build the stage-structured NLP and its solver (once).

    Args:
        model: Stage Functions.
        cfg: Planner settings.
        strategy: Its resolved solve strategy (information stages).
        limits: Actuator and motion limits (input box, speed and rate).
        formulation: ``exact``, ``projected`` or ``tracking`` (no information
            states; the gamma = 0 problem).
        constraints: World constraints (:mod:`rattle6d.planning.local.constraints`).
        warm: Interior-point start for warm starts (``cfg.warm_mu_init``,
            ``cfg.warm_bound_push``) instead of the cold one (``cfg.mu_init``, ...).
        max_iter: Iteration cap (default ``cfg.max_iter``); a capped solver is
            built for the RTI-like receding-horizon warm starts.
        mu_init: Initial barrier overriding the warm / cold one (capped cold solver).
    """
    import time

    t0 = time.perf_counter()
    mode, nx, nu, ne = model.mode, model.nx, model.nu, model.neta
    n, ni, dt = cfg.horizon_steps, strategy.info_steps, cfg.dt_s
    if formulation == "tracking":  # gamma = 0: no information states at all
        ni, nz = -1, nx
    else:
        nz = model.nz_exact if formulation == "exact" else model.nz_projected
    solver_name = cfg.solver

    x_start, x_goal = ca.MX.sym("x_start", nx), ca.MX.sym("x_goal", nx)
    eta = ca.MX.sym("eta", ne)
    scale = ca.MX.sym("scale", ne)
    f_prior_v = ca.MX.sym("f_prior", model.nvech)
    weights, floor, gamma = ca.MX.sym("w", ne), ca.MX.sym("floor", ne), ca.MX.sym("gamma")
    params = [x_start, x_goal, eta, scale, f_prior_v, weights, floor, gamma]
    mu = None
    if formulation == "projected":
        dmat = ca.MX.sym("D", ne, model.nr)
        mu = ca.MX.sym("mu", model.nr)
        params += [ca.vec(dmat), mu]
    p = ca.vertcat(*params)

    rw = cfg.weights.input_diagonal(mode)
    u_max = limits.wrench_bound(mode)

    w_list, lbx, ubx = [], [], []
    g_list, lbg, ubg, equality = [], [], [], []
    z_index, u_index = [], []
    cost = 0
    offset = 0

    def add_var(sym, lo, hi):
        nonlocal offset
        w_list.append(sym)
        lbx.append(lo)
        ubx.append(hi)
        idx = np.arange(offset, offset + sym.shape[0])
        offset += sym.shape[0]
        return idx

    def add_g(expr, lo, hi):
        g_list.append(expr)
        lbg.append(np.broadcast_to(lo, (expr.shape[0],)))
        ubg.append(np.broadcast_to(hi, (expr.shape[0],)))
        equality.extend(
            bool(a == b)
            for a, b in zip(
                np.broadcast_to(lo, (expr.shape[0],)),
                np.broadcast_to(hi, (expr.shape[0],)),
                strict=True,
            )
        )

    # Variables first, in stage order [z0, u0, z1, ..., zN].
    zs, us = [], []
    for k in range(n + 1):
        size = nz if k <= ni else nx
        zs.append(ca.MX.sym(f"z{k}", size))
        z_index.append(add_var(zs[k], np.full(size, -np.inf), np.full(size, np.inf)))
        if k < n:
            us.append(ca.MX.sym(f"u{k}", nu))
            u_index.append(add_var(us[k], -u_max, u_max))
    # Constraints in fatrop's order: [gap_0, path_0, gap_1, path_1, ..., path_N].
    for k in range(n + 1):
        z = zs[k]
        x = z[:nx]
        if k < n:
            u = us[k]
            if k < ni:
                if formulation == "exact":
                    z_next = model.step_exact(z, u, eta, dt, scale)
                else:
                    z_next = model.step_projected(z, u, eta, dt, dmat)
            else:
                z_next = model.step(x, u, eta, dt)
            add_g(zs[k + 1] - z_next, 0.0, 0.0)
        if k == 0:
            add_g(z - ca.vertcat(x_start, ca.DM.zeros(z.shape[0] - nx)), 0.0, 0.0)
        else:
            gp, lo, hi = _path_constraints(model, x, limits, constraints)
            add_g(gp, lo, hi)
        track = _state_error(mode, x, x_goal, cfg)
        if k == n:
            cost += cfg.weights.terminal * track
            gt, lo, hi = _terminal_region(mode, x, x_goal, cfg)
            add_g(gt, lo, hi)
            break
        cost += track + ca.sum1(ca.DM(rw) * us[k] ** 2)
        if k == ni and formulation != "tracking":
            cost += gamma * _information_cost(
                model, cfg, formulation, z, f_prior_v, weights, floor, mu
            )
    if ni == n and formulation != "tracking":
        cost += gamma * _information_cost(
            model, cfg, formulation, zs[n], f_prior_v, weights, floor, mu
        )
    nlp = {"x": ca.vertcat(*w_list), "p": p, "f": cost, "g": ca.vertcat(*g_list)}
    name, opts = solver_options(cfg, formulation, warm, max_iter, mu_init)
    if solver_name == "fatrop":
        opts = {"structure_detection": "auto", "equality": equality, **opts}
    solver = ca.nlpsol(name, solver_name, nlp, opts)
    constraint_fn = ca.Function(f"{name}_g", [nlp["x"], p], [nlp["g"]]).expand()
    return BuiltNlp(
        solver=solver,
        formulation=formulation,
        nw=offset,
        np_=p.shape[0],
        z_index=z_index,
        u_index=u_index,
        lbx=np.concatenate(lbx),
        ubx=np.concatenate(ubx),
        lbg=np.concatenate(lbg),
        ubg=np.concatenate(ubg),
        build_time_s=time.perf_counter() - t0,
        constraint_fn=constraint_fn,
    )
