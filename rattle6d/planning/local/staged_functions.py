r"""Derivatives of the local planner's stage Functions and the whole-problem Functions.

The second half of :mod:`rattle6d.planning.local.staged`: from a
:class:`~rattle6d.planning.local.staged.StagedProblem` (stage layout and value
Functions), the Jacobians and Lagrangian Hessians of each distinct stage (SX, built
once per kind), the Functions ``nlpsol`` asks for, which call them stage by stage,
and their C source.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca

if TYPE_CHECKING:
    from rattle6d.planning.local.staged import StagedProblem


# ---- derivative Functions of one stage kind ------------------------------------------------
def _dynamics_derivatives(fn: ca.Function) -> dict[str, ca.Function]:
    """``F``'s Jacobian and the derivatives of ``-lam' F`` (Hessian, parameter gradient)."""
    y, p = ca.SX.sym("y", fn.size1_in(0)), ca.SX.sym("p", fn.size1_in(1))
    f = fn(y, p)
    lam = ca.SX.sym("lam", f.shape[0])
    lag = -ca.dot(lam, f)
    hess, grad = ca.hessian(lag, y)
    name = fn.name()
    return {
        "jac": ca.Function(f"{name}_jac", [y, p], [f, -ca.jacobian(f, y)]),
        "hess": ca.Function(f"{name}_hess", [y, p, lam], [grad, hess]),
        "lagp": ca.Function(f"{name}_lagp", [y, p, lam], [ca.gradient(lag, p)]),
    }


def _local_derivatives(fn: ca.Function) -> dict[str, ca.Function]:
    """Cost gradient, constraint Jacobian and the derivatives of ``sigma l + lam' c``."""
    y, p = ca.SX.sym("y", fn.size1_in(0)), ca.SX.sym("p", fn.size1_in(1))
    cost, c = fn(y, p)
    sigma, lam = ca.SX.sym("sigma"), ca.SX.sym("lam", c.shape[0])
    lag = sigma * cost + ca.dot(lam, c)
    hess, grad = ca.hessian(lag, y)
    name = fn.name()
    return {
        "grad_f": ca.Function(f"{name}_grad_f", [y, p], [ca.gradient(cost, y)]),
        "jac": ca.Function(f"{name}_jac", [y, p], [c, ca.jacobian(c, y)]),
        "hess": ca.Function(f"{name}_hess", [y, p, sigma, lam], [grad, hess]),
        "lagp": ca.Function(f"{name}_lagp", [y, p, sigma, lam], [ca.gradient(lag, p)]),
    }


# ---- the whole-problem Functions -------------------------------------------------------
def nlp_functions(problem: StagedProblem) -> list[ca.Function]:
    """The Functions ``nlpsol`` loads, calling the stage Functions stage by stage."""
    st, nu = problem.stages, problem.nu
    dyn = {k: _dynamics_derivatives(f) for k, f in problem.dyn_fns.items()}
    loc = {k: _local_derivatives(f) for k, f in problem.loc_fns.items()}
    n = len(st) - 1
    w = ca.MX.sym("x", problem.nw)
    p = ca.MX.sym("p", problem.np_)
    ng = problem.lbg.shape[0]
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", ng)

    offsets = [int(idx[0]) for idx in problem.z_index]
    ys = [w[offsets[k] : offsets[k] + st[k].nz + (nu if k < n else 0)] for k in range(n + 1)]
    row_sizes, row = [], 0
    lam_d, lam_c = [], []
    for k in range(n + 1):
        nd = st[k + 1].nz if k < n else 0
        nc = problem.loc_fns[problem.local_key(k)].size1_out(1)
        lam_d.append(lam_g[row : row + nd])
        lam_c.append(lam_g[row + nd : row + nd + nc])
        row_sizes.append((nd, nc))
        row += nd + nc

    costs, g_parts, grad_f, jac_rows, hess_blocks, grad_l, grad_p = [], [], [], [], [], [], []
    for k in range(n + 1):
        y, ny = ys[k], ys[k].shape[0]
        lkey = problem.local_key(k)
        cost, c = problem.loc_fns[lkey](y, p)
        costs.append(cost)
        gl, hl = loc[lkey]["hess"](y, p, lam_f, lam_c[k])
        gp = loc[lkey]["lagp"](y, p, lam_f, lam_c[k])
        _, jc = loc[lkey]["jac"](y, p)
        if st[k].dynamics is not None:
            dkey = (st[k].dynamics, st[k].nz)
            nz_next = st[k + 1].nz
            z_next = w[offsets[k + 1] : offsets[k + 1] + nz_next]
            f_next, jd = dyn[dkey]["jac"](y, p)
            gd, hd = dyn[dkey]["hess"](y, p, lam_d[k])
            g_parts.append(z_next - f_next)
            jac_rows.append(_row(offsets[k], ca.horzcat(jd, ca.MX.eye(nz_next)), problem.nw))
            gl, hl = gl + gd, hl + hd
            gp = gp + dyn[dkey]["lagp"](y, p, lam_d[k])
        g_parts.append(c)
        jac_rows.append(_row(offsets[k], jc, problem.nw))
        grad_f.append(loc[lkey]["grad_f"](y, p))
        if k > 0:  # the previous gap is linear in z_k
            gl = gl + ca.vertcat(lam_d[k - 1], ca.MX.zeros(ny - st[k].nz))
        grad_l.append(gl)
        hess_blocks.append(hl)
        grad_p.append(gp)
    f = _sum(costs)
    g = ca.vertcat(*g_parts)
    xp = [w, p]
    names_xp = ["x", "p"]
    names_lag = ["x", "p", "lam_f", "lam_g"]
    return [
        ca.Function("nlp", xp, [f, g], names_xp, ["f", "g"]),
        ca.Function("nlp_f", xp, [f], names_xp, ["f"]),
        ca.Function("nlp_g", xp, [g], names_xp, ["g"]),
        ca.Function("nlp_grad_f", xp, [ca.vertcat(*grad_f)], names_xp, ["grad_f_x"]),
        ca.Function("nlp_jac_g", xp, [g, ca.vertcat(*jac_rows)], names_xp, ["g", "jac_g_x"]),
        ca.Function(
            "nlp_hess_l",
            [w, p, lam_f, lam_g],
            [ca.vertcat(*grad_l), ca.diagcat(*hess_blocks)],
            names_lag,
            ["grad_gamma_x", "hess_gamma_x_x"],
        ),
        ca.Function(
            "nlp_grad",
            [w, p, lam_f, lam_g],
            [f, g, ca.vertcat(*grad_l), _sum(grad_p)],
            names_lag,
            ["f", "g", "grad_gamma_x", "grad_gamma_p"],
        ),
    ]


def _row(offset: int, block, nw: int):
    """``block`` placed at column ``offset`` of a ``nw``-column sparse row block."""
    rows = block.shape[0]
    return ca.horzcat(ca.MX(rows, offset), block, ca.MX(rows, nw - offset - block.shape[1]))


def _sum(terms):
    total = terms[0]
    for t in terms[1:]:
        total = total + t
    return total


def generate_source(problem: StagedProblem) -> str:
    """C source of the library (every Function of :func:`nlp_functions`)."""
    gen = ca.CodeGenerator("local_nlp.c", {"with_header": False})
    for fn in nlp_functions(problem):
        gen.add(fn)
    return gen.dump()
