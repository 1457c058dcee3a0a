<?xml version="1.0"?>
<!--
  A second granite-table payload, for studies beyond the paper's: a 6.5 kg
  instrument bar on its own small air carriage (0.40 m x 0.14 m x 0.20 m,
  uniform box: Izz = m (a^2 + b^2) / 12 = 0.0973 kg m^2 about its CoM), held by
  the gripper off to the side, so its CoM sits at (0.12, -0.26) m from the
  robot's CM0 at the default grasp configuration: lighter than the paper's
  11.8 kg payload, with an offset in both table axes and a long-axis inertia.
-->
<robot name="granite_instrument">
  <link name="granite_instrument">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="6.5"/>
      <inertia ixx="0.0323" ixy="0" ixz="0" iyy="0.1083" iyz="0" izz="0.0973"/>
    </inertial>
    <visual>
      <geometry><box size="0.40 0.14 0.20"/></geometry>
      <material name="instrument_teal"><color rgba="0.15 0.60 0.60 1"/></material>
    </visual>
    <collision name="granite_instrument_box">
      <geometry><box size="0.40 0.14 0.20"/></geometry>
    </collision>
  </link>
  <joint name="granite_instrument_mount" type="fixed">
    <parent link="grasp_frame"/>
    <child link="granite_instrument"/>
    <origin xyz="-0.35892253 -0.26017232 0.02358835" rpy="0 3.14159265358979 0"/>
  </joint>
</robot>
