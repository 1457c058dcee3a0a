"""The local planner's NLP compiled stage by stage, against CasADi's in-memory build of it."""

import casadi as ca
import numpy as np
import pytest

from rattle6d import solver_store
from rattle6d.estimation.coordinates import ParameterCoordinates
from rattle6d.model.limits import Limits
from rattle6d.model.parameters import InertialParameters
from rattle6d.planning.local import staged_functions
from rattle6d.planning.local.constraints import BoxKeepIn, sphere_keep_out
from rattle6d.planning.local.planner import LocalPlanner
from rattle6d.planning.local.settings import LocalPlannerSettings

pytestmark = pytest.mark.skipif(not solver_store.compiler_available(), reason="no gcc")

TWIST_STD = (0.002, 0.002)
LIMITS = Limits(force_body_N=(0.4, 0.4, 0.4), torque_body_Nm=(0.04, 0.04, 0.04))
GRANITE_BODY = InertialParameters(31.368, [0.0, -0.1147, 0.0], np.diag([0.9, 0.9, 0.9818]))
ISS_BODY = InertialParameters(
    15.27, [0.01, -0.02, 0.03], [[0.30, 0.01, -0.01], [0.01, 0.35, 0.005], [-0.01, 0.005, 0.32]]
)
GRANITE_WORLD = (sphere_keep_out([0.15, 0.1], 0.04), BoxKeepIn([-0.8, -0.8], [0.8, 0.8]))
ISS_WORLD = (sphere_keep_out([0.1, 0.05, 0.05], 0.03),)
ISS_NAMES = ("m", "cx", "cy", "cz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")
FUNCTIONS = {  # name -> number of inputs
    "nlp_f": 2,
    "nlp_g": 2,
    "nlp_grad_f": 2,
    "nlp_jac_g": 2,
    "nlp_hess_l": 4,
    "nlp_grad": 4,
}


def planner(mode, compile_, constraints, parameter_map=None, **settings):
    s = LocalPlannerSettings(compile=compile_, **settings)
    return LocalPlanner(s, mode, LIMITS, TWIST_STD, constraints, parameter_map)


@pytest.fixture(scope="module")
def granite_coords():
    return ParameterCoordinates("granite", ("m", "cx", "cy", "Izz"), GRANITE_BODY)


@pytest.fixture(scope="module")
def granite_pair(granite_coords):
    """Compiled and in-memory planners of one short granite problem (exact form)."""
    kw = dict(horizon_steps=8)
    return tuple(
        planner("granite", c, GRANITE_WORLD, granite_coords.to_named_fn, **kw)
        for c in (True, False)
    )


def _dense(v) -> np.ndarray:
    return np.asarray(ca.densify(ca.DM(v)))


def assert_same_functions(compiled, in_memory, seed: int) -> None:
    """Every Function fatrop calls, at random points: values equal, derivatives to rounding."""
    rng = np.random.default_rng(seed)
    assert compiled.nw == in_memory.nw and compiled.np_ == in_memory.np_
    np.testing.assert_array_equal(compiled.lbg, in_memory.lbg)
    np.testing.assert_array_equal(compiled.ubg, in_memory.ubg)
    np.testing.assert_array_equal(compiled.lbx, in_memory.lbx)
    for _ in range(3):
        w = 0.3 * rng.standard_normal(compiled.nw)
        p = 1.0 + 0.1 * rng.standard_normal(compiled.np_)
        lam = rng.standard_normal(compiled.lbg.shape[0])
        args = (w, p, 1.7, lam)
        for name, n_in in FUNCTIONS.items():
            a = compiled.solver.get_function(name)(*args[:n_in])
            b = in_memory.solver.get_function(name)(*args[:n_in])
            a, b = (a, b) if isinstance(a, tuple | list) else ((a,), (b,))
            for i, (va, vb) in enumerate(zip(a, b, strict=True)):
                da, db = _dense(va), _dense(vb)
                scale = max(1.0, float(np.max(np.abs(db))))
                np.testing.assert_allclose(
                    da, db, rtol=0, atol=1e-12 * scale, err_msg=f"{name}[{i}]"
                )


def test_granite_functions_equal_the_in_memory_build(granite_pair):
    compiled, in_memory = granite_pair
    assert compiled.nlps.compiled and not in_memory.nlps.compiled
    for attr in ("cold", "warm"):
        assert_same_functions(getattr(compiled.nlps, attr), getattr(in_memory.nlps, attr), 0)
    assert_same_functions(compiled.nlps.tracking[False], in_memory.nlps.tracking[False], 1)
    # cold and warm starts share one library: same loaded Function
    g_cold = compiled.nlps.cold.solver.get_function("nlp_g")
    assert g_cold.name() == compiled.nlps.warm.solver.get_function("nlp_g").name()


def test_iss_projected_functions_equal_the_in_memory_build():
    """6-DOF projected form: information stages, the first plain stage, plain ones, last."""
    coords = ParameterCoordinates("iss", ISS_NAMES, ISS_BODY)
    kw = dict(horizon_steps=5, info_horizon_steps=2, directions=3)
    compiled, in_memory = (planner("iss", c, ISS_WORLD, coords.to_named_fn, **kw) for c in (1, 0))
    assert compiled.formulation == "projected" and compiled.nlps.compiled
    assert_same_functions(compiled.nlps.cold, in_memory.nlps.cold, 2)
    assert_same_functions(compiled.nlps.tracking[True], in_memory.nlps.tracking[True], 3)


def _problem(coords):
    eta = coords.from_parameters(GRANITE_BODY)
    std = np.array([0.1, 0.02, 0.02, 0.2])
    return eta, np.diag(1 / std**2), 1 / std**2


def test_compiled_plans_equal_in_memory_plans(granite_pair, granite_coords):
    eta, prior, w = _problem(granite_coords)
    x0, xg = np.zeros(6), np.array([0.01, 0.004, 0.0, 0.0, 0.0, 0.0])
    for p in granite_pair:
        p.reset()
    for gamma in (0.0, 10.0):
        a, b = (p.plan(x0, xg, eta, prior, gamma, weights=w) for p in granite_pair)
        assert a.success and b.success, (a.message, b.message)
        assert a.iterations == b.iterations
        np.testing.assert_allclose(a.states, b.states, rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.inputs, b.inputs, rtol=0, atol=1e-9)


def test_a_stored_library_gives_the_fresh_build_bit_for_bit(tmp_path, monkeypatch, granite_coords):
    monkeypatch.setenv("RATTLE6D_CACHE_DIR", str(tmp_path))
    eta, prior, w = _problem(granite_coords)
    x0, xg = np.zeros(6), np.array([0.008, -0.004, 0.0, 0.0, 0.0, 0.0])
    kw = dict(horizon_steps=6)
    fresh = planner("granite", True, GRANITE_WORLD, granite_coords.to_named_fn, **kw)
    assert fresh.nlps.compiled
    built = sorted(p.name for p in (tmp_path / "solvers").glob("*.so"))
    assert len(built) == 2  # the exact form and the tracking (gamma = 0) form

    def no_generation(problem):
        raise AssertionError("a stored library must not be generated again")

    monkeypatch.setattr(staged_functions, "generate_source", no_generation)
    stored = planner("granite", True, GRANITE_WORLD, granite_coords.to_named_fn, **kw)
    assert stored.nlps.compiled
    for gamma in (0.0, 8.0):
        a = fresh.plan(x0, xg, eta, prior, gamma, weights=w, warm_start=False)
        b = stored.plan(x0, xg, eta, prior, gamma, weights=w, warm_start=False)
        assert a.success
        np.testing.assert_array_equal(a.states, b.states)
        np.testing.assert_array_equal(a.inputs, b.inputs)
    assert sorted(p.name for p in (tmp_path / "solvers").glob("*.so")) == built


def test_without_gcc_the_planner_builds_in_memory(monkeypatch, granite_coords, granite_pair):
    monkeypatch.setattr(solver_store.shutil, "which", lambda name: None)
    p = planner("granite", True, GRANITE_WORLD, granite_coords.to_named_fn, horizon_steps=8)
    assert not p.nlps.compiled
    eta, prior, w = _problem(granite_coords)
    x0, xg = np.zeros(6), np.array([0.01, 0.004, 0.0, 0.0, 0.0, 0.0])
    in_memory = granite_pair[1]
    in_memory.reset()
    a = p.plan(x0, xg, eta, prior, 5.0, weights=w)
    b = in_memory.plan(x0, xg, eta, prior, 5.0, weights=w)
    assert a.success
    np.testing.assert_array_equal(a.states, b.states)  # the same (in-memory) path


def test_ipopt_planners_build_in_memory(granite_coords):
    p = planner("granite", True, (), granite_coords.to_named_fn, horizon_steps=4, solver="ipopt")
    assert not p.nlps.compiled
