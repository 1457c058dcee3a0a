<?xml version="1.0"?>
<!--
  Granite-table air-bearing carriage under Astrobee (fragment: attaches to the
  robot's `body` link). Mass and Izz are tuned so that Astrobee + arm + carriage
  is 19.568 kg with Izz = 0.282 kg m^2 about its own CoM, the paper's Table
  "Simulation and hardware ground truth" (the public carriage model is 9.8838 kg,
  Izz 0.0923; ours also stands for tanks and batteries). Checked by
  tests/model/test_robot.py.
-->
<robot name="carriage">
  <link name="carriage">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="9.296361332"/>
      <inertia ixx="0.09" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.110410487"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.16" length="0.12"/></geometry>
      <material name="carriage_grey"><color rgba="0.35 0.35 0.38 1"/></material>
    </visual>
    <collision name="carriage_cylinder">
      <geometry><cylinder radius="0.16" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="carriage_mount" type="fixed">
    <parent link="body"/>
    <child link="carriage"/>
    <origin xyz="0 0 -0.22" rpy="0 0 0"/>
  </joint>
</robot>
