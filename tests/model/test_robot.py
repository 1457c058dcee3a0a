import numpy as np
import pinocchio as pin
import pytest

from rattle6d.model.parameters import InertialParameters
from rattle6d.model.robot import rigid_body_model


def test_granite_composite_reproduces_paper_table(granite_robot):
    """Paper Table "Simulation and hardware ground truth", sim column."""
    robot_only = granite_robot.robot_parameters
    assert robot_only.mass_kg == pytest.approx(19.568, abs=5e-4)
    assert robot_only.inertia_com_kgm2[2, 2] == pytest.approx(0.282, abs=5e-4)
    np.testing.assert_allclose(robot_only.com_body_m, 0.0, atol=1e-12)
    payload = granite_robot.payload_parameters
    assert payload.mass_kg == pytest.approx(11.8)
    assert payload.com_body_m[:2] == pytest.approx([0.0, -0.305], abs=1e-8)
    assert payload.inertia_com_kgm2[2, 2] == pytest.approx(0.015, abs=1e-9)
    combined = granite_robot.parameters
    assert combined.mass_kg == pytest.approx(31.368, abs=5e-4)
    assert round(combined.com_body_m[1], 3) == -0.115
    assert combined.com_body_m[0] == pytest.approx(0.0, abs=1e-8)
    # The paper prints 0.980; the parallel-axis composite of its own columns is
    # 0.9818 (parallel-axis check of the paper's two columns), what a rigid attachment gives.
    izz_parallel_axis = (
        0.282
        + 0.015
        + 19.568 * (11.8 * 0.305 / 31.368) ** 2
        + 11.8 * (0.305 - 11.8 * 0.305 / 31.368) ** 2
    )
    assert combined.inertia_com_kgm2[2, 2] == pytest.approx(izz_parallel_axis, rel=1e-6)
    assert combined.inertia_com_kgm2[2, 2] == pytest.approx(0.980, rel=2.5e-3)


def test_iss_robot_uses_flight_software_body_and_arm_masses(iss_robot):
    arm = 0.3078 + 0.1623 + 0.1033 + 0.04 + 0.0116 + 0.04 + 0.02285
    assert iss_robot.robot_parameters.mass_kg == pytest.approx(9.583788668 + arm)
    assert iss_robot.parameters.mass_kg == pytest.approx(9.583788668 + arm + 5.0)
    assert iss_robot.full_model.nv == 6 + 6
    assert iss_robot.model.nv == 6
    assert np.allclose(iss_robot.full_model.gravity.vector, 0.0)


def test_composite_equals_reduced_model_about_cm0(iss_robot):
    reduced = pin.buildReducedModel(
        iss_robot.full_model, iss_robot.arm_joint_ids, iss_robot.q_grasp
    )
    at_cm0 = iss_robot.placement_cm0_in_base.inverse().act(reduced.inertias[1])
    np.testing.assert_allclose(
        iss_robot.parameters.dynamic_parameters(), at_cm0.toDynamicParameters(), atol=1e-12
    )


def test_cm0_frame_is_the_robot_centre_of_mass(granite_robot):
    model = pin.buildModelFromXML(granite_robot._robot_only_xml, pin.JointModelPlanar())
    data = model.createData()
    q = pin.neutral(model)
    for j in range(2, model.njoints):
        name = model.names[j]
        q[model.idx_qs[j]] = granite_robot.q_grasp[
            granite_robot.full_model.idx_qs[granite_robot.full_model.getJointId(name)]
        ]
    com_base = pin.centerOfMass(model, data, q)
    np.testing.assert_allclose(
        granite_robot.placement_cm0_in_base.translation, com_base, atol=1e-12
    )


def test_collision_parts_cover_body_modules_arm_and_payload(iss_robot, granite_robot):
    names = {p.name.rsplit("_", 1)[0] for p in iss_robot.collision_parts}
    assert {"body", "pmc_left", "pmc_right", "arm_proximal_link", "cargo_bag"} <= names
    bag = next(p for p in iss_robot.collision_parts if p.name.startswith("cargo_bag"))
    # bag centre: grasp frame (-0.24, 0, -0.085) in the body link, 0.2 m further aft
    centre_base = iss_robot.placement_cm0_in_base.act(bag.placement_in_body[:3, 3])
    np.testing.assert_allclose(centre_base, [-0.44, 0.0, -0.085], atol=1e-9)
    assert granite_robot.bounding_radius_m > 0.305 + 0.12


def test_rigid_body_model_carries_the_parameters():
    body = InertialParameters(3.0, [0.01, -0.02, 0.03], np.diag([0.1, 0.12, 0.15]))
    for mode, nv in (("iss", 6), ("granite", 3)):
        model = rigid_body_model(mode, body)
        assert model.nv == nv
        np.testing.assert_allclose(
            model.inertias[1].toDynamicParameters(), body.dynamic_parameters()
        )
