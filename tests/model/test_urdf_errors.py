"""Every bad robot description raises a URDFError naming the file and element."""

import re
from dataclasses import replace

import pytest

from rattle6d.exceptions import Rattle6dError, URDFError
from rattle6d.model.robot import load_robot
from rattle6d.model.spec import URDF_DIR, RobotSpec

GOOD_LINK = """<link name="{name}"><inertial><mass value="{mass}"/>
<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial></link>"""


def fragment(tmp_path, name="box", parent="grasp_frame", mass=1.0, ixx=0.1, iyy=0.1, izz=0.1):
    link = GOOD_LINK.format(name=name, mass=mass, ixx=ixx, iyy=iyy, izz=izz)
    text = (
        f'<robot name="frag">{link}<joint name="{name}_mount" type="fixed">'
        f'<parent link="{parent}"/><child link="{name}"/></joint></robot>'
    )
    path = tmp_path / f"{name}.urdf"
    path.write_text(text)
    return path


def build(path):
    return load_robot(RobotSpec(mode="iss", attachments=(path,), payload=0))


def test_missing_file(tmp_path):
    expected = re.escape(f"{tmp_path / 'nope.urdf'}: URDF file not found")
    with pytest.raises(URDFError, match=expected):
        build(tmp_path / "nope.urdf")


def test_malformed_xml(tmp_path):
    path = tmp_path / "bad.urdf"
    path.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(URDFError, match=r"bad.urdf: malformed XML"):
        build(path)


def test_unknown_parent_link(tmp_path):
    path = fragment(tmp_path, parent="gripper_palm")
    with pytest.raises(
        URDFError,
        match=r"box.urdf: joint 'box_mount' attaches to unknown link "
        r"'gripper_palm'; known links: .*grasp_frame",
    ):
        build(path)


def test_joint_child_that_the_file_does_not_define(tmp_path):
    path = fragment(tmp_path)
    path.write_text(path.read_text().replace('<child link="box"/>', '<child link="crate"/>'))
    with pytest.raises(
        URDFError, match=r"box.urdf: joint 'box_mount' has child link 'crate', which this file"
    ):
        build(path)


def test_link_that_is_the_child_of_two_joints(tmp_path):
    path = fragment(tmp_path)
    text = path.read_text()
    joint = text[text.index("<joint") : text.index("</robot>")]
    second = joint.replace("box_mount", "box_mount_2")
    path.write_text(text.replace("</robot>", second + "</robot>"))
    with pytest.raises(URDFError, match=r"link 'box' is the child of two joints"):
        build(path)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"mass": 0.0}, r'<mass value="0.0"> must be > 0'),
        ({"mass": -2.0}, r'<mass value="-2.0"> must be > 0'),
        ({"izz": -0.1}, r"link 'box' <inertial>: inertia about the CoM must be positive definite"),
        ({"ixx": 0.01, "iyy": 0.01, "izz": 0.5}, r"link 'box' <inertial>: .*triangle inequality"),
    ],
)
def test_non_physical_inertial(tmp_path, kwargs, message):
    with pytest.raises(URDFError, match=r"box.urdf: " + message):
        build(fragment(tmp_path, **kwargs))


def test_duplicate_link_name(tmp_path):
    with pytest.raises(URDFError, match=r"link name\(s\) \['body'\] already exist"):
        build(fragment(tmp_path, name="body"))


def test_unknown_arm_joint_and_out_of_range_grasp():
    spec = RobotSpec(mode="iss", arm_configuration_rad={"elbow": 0.1})
    with pytest.raises(URDFError, match=r"unknown arm joint 'elbow'; allowed: arm_proximal_joint"):
        load_robot(spec)
    spec = replace(spec, arm_configuration_rad={"arm_distal_joint": 2.0})
    with pytest.raises(
        URDFError,
        match=r"grasp angle of 'arm_distal_joint' must be in "
        r"\[-1.57079, 1.57079\] rad, got 2",
    ):
        load_robot(spec)


def test_unknown_frame_name(iss_robot):
    with pytest.raises(URDFError, match=r"unknown frame 'tool0'; known frames: universe"):
        iss_robot.frame_id("tool0")
    assert iss_robot.frame_id("grasp_frame") > 0


def test_unknown_mode():
    with pytest.raises(Rattle6dError, match=r"unknown mode 'mars'; allowed: granite, iss"):
        load_robot(RobotSpec(urdf=URDF_DIR / "astrobee.urdf", mode="mars"))
