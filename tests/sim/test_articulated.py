"""The CasADi plant step against Pinocchio's ``aba`` and ``integrate``."""

import pickle

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from rattle6d.model.robot import load_robot
from rattle6d.model.spec import URDF_DIR, RobotSpec
from rattle6d.sim import articulated
from rattle6d.sim.multibody import MultibodyPlant


def symbolic(model):
    joints = articulated._joints(model)
    q, v = ca.SX.sym("q", model.nq), ca.SX.sym("v", model.nv)
    tau, params = ca.SX.sym("tau", model.nv), ca.SX.sym("p", 10 * len(joints))
    acc = ca.Function(
        "a", [q, v, tau, params], [articulated.aba(joints, model.nv, q, v, tau, params)]
    )
    step = ca.Function("i", [q, v], [articulated.integrate(joints, q, v)])
    return acc, step


def random_inertia(rng):
    rot = pin.exp3(rng.normal(size=3))
    principal = rng.uniform(0.01, 0.1, size=3)
    return pin.Inertia(
        rng.uniform(0.5, 3.0), rng.normal(size=3) * 0.1, rot @ np.diag(principal) @ rot.T
    )


def chain_model(root, rng):
    """A root and one joint of every other kind written in CasADi, at random placements."""
    model = pin.Model()
    parent = model.addJoint(0, root, pin.SE3.Identity(), "root")
    model.appendBodyToJoint(parent, random_inertia(rng), pin.SE3.Identity())
    axis = rng.normal(size=3)
    for joint in (
        pin.JointModelRX(),
        pin.JointModelRY(),
        pin.JointModelRevoluteUnaligned(axis / np.linalg.norm(axis)),
        pin.JointModelPZ(),
        pin.JointModelPrismaticUnaligned(axis / np.linalg.norm(axis)),
    ):
        parent = model.addJoint(parent, joint, pin.SE3.Random(), f"j{model.njoints}")
        model.appendBodyToJoint(parent, random_inertia(rng), pin.SE3.Identity())
    model.gravity = pin.Motion.Zero()
    return model


@pytest.fixture(scope="module")
def plants(iss_robot, granite_robot):
    out = {}
    for robot in (iss_robot, granite_robot):
        for servo in (20.0, None):
            out[(robot.mode.name, servo)] = MultibodyPlant(robot, servo, 0.7)
    return out


@pytest.mark.parametrize("root", [pin.JointModelFreeFlyer(), pin.JointModelPlanar()], ids=str)
def test_aba_and_integrate_match_pinocchio_on_every_joint_kind(root):
    rng = np.random.default_rng(3)
    model = chain_model(root, rng)
    assert articulated.supported(model)
    acc, step = symbolic(model)
    params = articulated.StepFunction.parameters(model)
    data = model.createData()
    for scale in (1.0, 1e-3, 1e-6, 0.0):  # down to the series expansions and zero
        for _ in range(10):
            q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
            v, tau = rng.normal(size=model.nv), rng.normal(size=model.nv)
            ref = pin.aba(model, data, q, v, tau)
            got = np.array(acc(q, v, tau, params)).ravel()
            np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
            dv = scale * rng.normal(size=model.nv)
            got = np.array(step(q, dv)).ravel()
            np.testing.assert_allclose(got, pin.integrate(model, q, dv), rtol=0, atol=1e-14)


@pytest.mark.parametrize(
    "key", [("iss", 20.0), ("iss", None), ("granite", 20.0), ("granite", None)]
)
def test_plant_step_matches_numpy_rk4_on_pinocchio(plants, key):
    plant = plants[key]
    rng = np.random.default_rng(1)
    q = plant.q_ref.copy()
    v = 0.1 * rng.normal(size=plant.model.nv)
    q_ref, v_ref = q.copy(), v.copy()
    for _ in range(250):  # one second, the servo ringing
        force = rng.normal(size=plant.nv_root)
        q, v = plant.step(q, v, force, 0.004)
        q_ref, v_ref = plant.step_numpy(q_ref, v_ref, force, 0.004)
    np.testing.assert_allclose(q, q_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, v_ref, rtol=0, atol=1e-11)
    assert plant._buffers  # the Function ran, not the numpy step


def test_compiled_step_computes_the_virtual_machines_bits(plants):
    plant = plants[("iss", 20.0)]
    fn = articulated.StepFunction(plant.model, plant.nq_root, plant.nv_root)
    if not fn.compiled:
        pytest.skip("no C compiler: only the virtual machine runs")
    vm = fn._build()
    rng = np.random.default_rng(2)
    args = [plant.q_ref, 0.1 * rng.normal(size=12), rng.normal(size=6), 0.004]
    args += [fn.parameters(plant.model), plant._neg_stiffness, plant.damping, plant._q_ref_arm]
    for a, b in zip(fn.function(*args), vm(*args), strict=True):
        assert np.array_equal(np.array(a), np.array(b))


def test_one_library_serves_every_payload_of_a_robot(iss_robot, plants):
    """Inertias and servo gains are inputs: another payload reuses the library."""
    other = load_robot(
        RobotSpec(
            mode="iss",
            attachments=(URDF_DIR / "granite_payload.urdf",),
            payload=0,
            arm_configuration_rad={"arm_proximal_joint": 0.3},
        )
    )
    a = MultibodyPlant(iss_robot, 20.0, 0.7)
    b = MultibodyPlant(other, 20.0, 0.7)
    fa = articulated.StepFunction(a.model, a.nq_root, a.nv_root)
    fb = articulated.StepFunction(b.model, b.nq_root, b.nv_root)
    assert fa._material() == fb._material()
    assert not np.allclose(fa.parameters(a.model), fb.parameters(b.model))
    locked = plants[("iss", None)]
    assert articulated.StepFunction(locked.model, 7, 6)._material() != fa._material()


def test_a_joint_it_does_not_write_keeps_the_numpy_step(plants, monkeypatch):
    model = pin.Model()
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.addJoint(root, pin.JointModelRUBZ(), pin.SE3.Identity(), "wheel")
    assert not articulated.supported(model)
    plant = MultibodyPlant.__new__(MultibodyPlant)
    plant.__dict__.update(plants[("iss", 20.0)].__dict__, _buffers=None)
    monkeypatch.setattr(articulated, "supported", lambda _model: False)
    rng = np.random.default_rng(4)
    q, v, force = plant.q_ref, 0.1 * rng.normal(size=12), rng.normal(size=6)
    got = plant.step(q, v, force, 0.004)
    ref = plant.step_numpy(q, v, force, 0.004)
    assert plant._buffers is False
    for a, b in zip(got, ref, strict=True):
        assert np.array_equal(a, b)


def test_a_pickled_plant_steps_as_before(plants):
    plant = plants[("granite", 20.0)]
    q, v = plant.q_ref, np.full(plant.model.nv, 0.05)
    plant.step(q, v, np.ones(3), 0.004)
    clone = pickle.loads(pickle.dumps(plant))
    expected = plant.step(q, v, np.ones(3), 0.004)
    for a, b in zip(clone.step(q, v, np.ones(3), 0.004), expected, strict=True):
        assert np.array_equal(a, b)
