r"""The local planner's NLP (:mod:`rattle6d.planning.local.nlp`) compiled stage by stage.

Same decision vector, parameters, bounds, costs and constraints as
:func:`~rattle6d.planning.local.nlp.build_nlp`, but the derivatives the solver
needs are assembled from small per-stage Functions instead of being derived by
CasADi on the whole expanded problem (for the 6-DOF planner that derivation is
~4 s per solver and its Hessian 1.6 million VM instructions, 40 copies of one stage).

With :math:`y_k = [z_k, u_k]` (consecutive in :math:`w`), the Lagrangian
:math:`\sigma f + \lambda^T g` splits into stage terms

.. math::
    L_k(y_k) = \sigma\, \ell_k(y_k) - \lambda_{d,k}^T F_k(y_k) + \lambda_{c,k}^T c_k(y_k),

(the gap :math:`z_{k+1} - F_k` is linear in :math:`z_{k+1}`, whose gradient gets
:math:`\lambda_{d,k}` and whose Hessian nothing), so the Hessian is block
diagonal with one :math:`(n_{z,k} + n_u)` block per stage: exactly fatrop's layout.
Each distinct stage (dynamics with or without information states; start, path or
terminal constraints and costs) is one set of SX Functions; the whole-problem
Functions (``nlp``, ``nlp_f``, ``nlp_g``, ``nlp_grad_f``, ``nlp_jac_g``,
``nlp_hess_l``, ``nlp_grad``, the names and I/O schemes ``nlpsol`` asks for) call
them per stage. They are generated as C, compiled once per machine and kept in
:mod:`rattle6d.solver_store`; ``nlpsol`` then loads them from the library and
derives nothing.

The values equal the in-memory build's; the derivatives are the same
mathematics computed in another order, so solutions agree to rounding (measured:
``tools/bench_run_speed.py --compare-builds``), and a machine always takes the
same path (compiled when gcc and the cache are available).
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from rattle6d.model.limits import Limits
from rattle6d.planning.local import staged_functions
from rattle6d.planning.local.model import InformationModel
from rattle6d.planning.local.nlp import (
    BuiltNlp,
    _information_cost,
    _path_constraints,
    _state_error,
    _terminal_region,
)
from rattle6d.planning.local.settings import LocalPlannerSettings
from rattle6d.planning.local.strategy import SolveStrategy
from rattle6d.solver_store import discard, stored_library


@dataclass(frozen=True)
class _Stage:
    """What stage ``k`` is made of (stages with equal kinds share their Functions)."""

    nz: int  # size of z_k
    dynamics: str | None  # "info", "plain" or None (the last stage)
    local: str  # "start", "path" or "terminal"
    information: bool  # the information cost sits on this stage


@dataclass
class StagedProblem:
    """The stage layout, symbolic parameters and value Functions of one NLP.

    Built in ~0.1 s: enough to name the compiled library (its key) and to make the
    bounds; the derivative Functions are only built when the library is missing.
    """

    formulation: str
    stages: list[_Stage]
    nu: int
    np_: int
    dyn_fns: dict[tuple, ca.Function]  # (kind, nz) -> (y, p) -> F
    loc_fns: dict[tuple, ca.Function]  # (nz, local, information, last) -> (y, p) -> (l, c)
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    z_index: list[np.ndarray]
    u_index: list[np.ndarray]

    @property
    def nw(self) -> int:
        """Decision variables."""
        return self.lbx.shape[0]

    def local_key(self, k: int) -> tuple:
        """Key of stage ``k``'s cost-and-constraint Function in :attr:`loc_fns`."""
        s = self.stages[k]
        return (s.nz, s.local, s.information, k == len(self.stages) - 1)

    def material(self) -> bytes:
        """Everything the generated code depends on (for the library key)."""
        h = hashlib.sha256()
        for module in (__file__, staged_functions.__file__):  # how it all is assembled
            h.update(Path(module).read_bytes())
        h.update(repr((self.formulation, self.stages, self.nu, self.np_)).encode())
        for key in sorted(self.dyn_fns, key=repr):
            h.update(repr(key).encode() + self.dyn_fns[key].serialize().encode())
        for key in sorted(self.loc_fns, key=repr):
            h.update(repr(key).encode() + self.loc_fns[key].serialize().encode())
        return h.digest()


def staged_problem(
    model: InformationModel,
    cfg: LocalPlannerSettings,
    strategy: SolveStrategy,
    limits: Limits,
    formulation: str,
    constraints=(),
) -> StagedProblem:
    """Stage layout, bounds and per-stage value Functions (same problem as ``build_nlp``)."""
    mode, nx, nu, ne = model.mode, model.nx, model.nu, model.neta
    n, ni, dt = cfg.horizon_steps, strategy.info_steps, cfg.dt_s
    if formulation == "tracking":
        ni, nz = -1, nx
    else:
        nz = model.nz_exact if formulation == "exact" else model.nz_projected
    sizes = [ne, ne, model.nvech, ne, ne, 1]  # eta, scale, F_prior, w, floor, gamma
    if formulation == "projected":
        sizes += [ne * model.nr, model.nr]
    np_ = 2 * nx + sum(sizes)

    stages = []
    for k in range(n + 1):
        nz_k = nz if k <= ni else nx
        dyn = None if k == n else ("info" if k < ni else "plain")
        local = "start" if k == 0 else ("terminal" if k == n else "path")
        info = formulation != "tracking" and k == ni
        stages.append(_Stage(nz_k, dyn, local, info))

    p = ca.SX.sym("p", np_)
    parts = ca.vertsplit(p, np.cumsum([0, nx, nx, *sizes]).tolist())
    x_start, x_goal, eta, scale, f_prior_v, weights, floor, gamma = parts[:8]
    dmat = ca.reshape(parts[8], ne, model.nr) if formulation == "projected" else None
    mu = parts[9] if formulation == "projected" else None
    rw = ca.DM(cfg.weights.input_diagonal(mode))
    u_max = limits.wrench_bound(mode)

    dyn_fns: dict[tuple, ca.Function] = {}
    loc_fns: dict[tuple, ca.Function] = {}
    lbg, ubg = [], []
    for k, st in enumerate(stages):
        last = k == n
        y = ca.SX.sym("y", st.nz + (0 if last else nu))
        z, u = y[: st.nz], y[st.nz :]
        x = z[:nx]
        if st.dynamics is not None:
            nz_next = stages[k + 1].nz
            key = (st.dynamics, st.nz)
            if key not in dyn_fns:
                if st.dynamics == "info" and formulation == "exact":
                    f_next = model.step_exact(z, u, eta, dt, scale)
                elif st.dynamics == "info":
                    f_next = model.step_projected(z, u, eta, dt, dmat)
                else:
                    f_next = model.step(x, u, eta, dt)
                dyn_fns[key] = ca.Function(f"dyn_{len(dyn_fns)}", [y, p], [f_next])
            lbg.append(np.zeros(nz_next))
            ubg.append(np.zeros(nz_next))
        # local constraints and cost, in build_nlp's order
        if st.local == "start":
            c = z - ca.vertcat(x_start, ca.DM.zeros(st.nz - nx))
            lo = hi = np.zeros(st.nz)
        else:
            c, lo, hi = _path_constraints(model, x, limits, constraints)
            if last:
                ct, lo_t, hi_t = _terminal_region(mode, x, x_goal, cfg)
                c, lo, hi = ca.vertcat(c, ct), np.r_[lo, lo_t], np.r_[hi, hi_t]
        lbg.append(np.broadcast_to(lo, (c.shape[0],)))
        ubg.append(np.broadcast_to(hi, (c.shape[0],)))
        key = (st.nz, st.local, st.information, last)  # = StagedProblem.local_key(k)
        if key not in loc_fns:
            track = _state_error(mode, x, x_goal, cfg)
            cost = cfg.weights.terminal * track if last else track + ca.sum1(rw * u**2)
            if st.information:
                info = _information_cost(model, cfg, formulation, z, f_prior_v, weights, floor, mu)
                cost = cost + gamma * info
            loc_fns[key] = ca.Function(f"loc_{len(loc_fns)}", [y, p], [cost, c])

    z_index, u_index, lbx, ubx, offset = [], [], [], [], 0
    for k, st in enumerate(stages):
        z_index.append(np.arange(offset, offset + st.nz))
        lbx.append(np.full(st.nz, -np.inf))
        ubx.append(np.full(st.nz, np.inf))
        offset += st.nz
        if k < n:
            u_index.append(np.arange(offset, offset + nu))
            lbx.append(-u_max)
            ubx.append(u_max)
            offset += nu
    return StagedProblem(
        formulation,
        stages,
        nu,
        np_,
        dyn_fns,
        loc_fns,
        np.concatenate(lbx),
        np.concatenate(ubx),
        np.concatenate(lbg).astype(float),
        np.concatenate(ubg).astype(float),
        z_index,
        u_index,
    )


# ---- the solvers -------------------------------------------------------------------------
class CompiledNlp:
    """One formulation's stored library; every solver variant of it loads the same file.

    Attributes:
        problem: The stage layout and bounds.
        path: The compiled library.
        constraint_fn: ``(w, p) -> g`` from the library.
    """

    def __init__(self, problem: StagedProblem, path: Path) -> None:
        self.problem = problem
        self.path = path
        self.constraint_fn = ca.external("nlp_g", str(path))
        self._equality = [bool(a == b) for a, b in zip(problem.lbg, problem.ubg, strict=True)]

    def built(self, name: str, opts: dict) -> BuiltNlp:
        """A fatrop solver ``name`` with the options ``opts`` (its structure detected)."""
        t0 = time.perf_counter()
        opts = {k: v for k, v in opts.items() if k not in ("expand", "equality")}
        opts = {**opts, "structure_detection": "auto", "equality": self._equality}
        solver = ca.nlpsol(name, "fatrop", str(self.path), opts)
        pr = self.problem
        return BuiltNlp(
            solver=solver,
            formulation=pr.formulation,
            nw=pr.nw,
            np_=pr.np_,
            z_index=pr.z_index,
            u_index=pr.u_index,
            lbx=pr.lbx,
            ubx=pr.ubx,
            lbg=pr.lbg,
            ubg=pr.ubg,
            build_time_s=time.perf_counter() - t0,
            constraint_fn=self.constraint_fn,
        )


def compiled_nlp(
    model: InformationModel,
    cfg: LocalPlannerSettings,
    strategy: SolveStrategy,
    limits: Limits,
    formulation: str,
    constraints=(),
) -> CompiledNlp | None:
    """The stored library of one formulation (compiled on a miss), or ``None``.

    ``None``: no compiler, no writable cache, or a library that does not load (it
    is removed, so the next call rebuilds it); the caller builds in memory.
    """
    problem = staged_problem(model, cfg, strategy, limits, formulation, constraints)
    name = f"local_{model.mode.name}_{formulation}"
    path = stored_library(
        name, problem.material(), lambda: staged_functions.generate_source(problem)
    )
    if path is None:
        return None
    try:
        return CompiledNlp(problem, path)
    except RuntimeError:
        discard(path)
        return None
