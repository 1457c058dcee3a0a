<?xml version="1.0"?>
<!--
  ISS cargo transfer bag held by the gripper (fragment: attaches to
  `grasp_frame`). A 5.0 kg soft bag, 0.40 x 0.30 x 0.20 m, contents slightly
  off-centre; inertia of a uniform box of that size about its CoM.
-->
<robot name="cargo_bag">
  <link name="cargo_bag">
    <inertial>
      <origin xyz="0.02 0.01 -0.01" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.0541667" ixy="0" ixz="0" iyy="0.0833333" iyz="0" izz="0.1041667"/>
    </inertial>
    <visual>
      <geometry><box size="0.40 0.30 0.20"/></geometry>
      <material name="bag_white"><color rgba="0.95 0.93 0.85 1"/></material>
    </visual>
    <collision name="cargo_bag_box">
      <geometry><box size="0.40 0.30 0.20"/></geometry>
    </collision>
  </link>
  <joint name="cargo_bag_mount" type="fixed">
    <parent link="grasp_frame"/>
    <child link="cargo_bag"/>
    <origin xyz="0.20 0 0" rpy="0 0 0"/>
  </joint>
</robot>
