<?xml version="1.0"?>
<!--
  The RATTLE paper's granite-table payload on its own air carriage (fragment:
  attaches to `grasp_frame`). Payload + carriage = 11.8 kg, Izz = 0.015 kg m^2
  about its CoM, CoM at (0, -0.305) m from the robot's CM0 in the table plane
  (paper, Table "Simulation and hardware ground truth"). The gripper holds it by
  a rigid handle, so the mount offset below places the CoM there at the default
  grasp configuration.
-->
<robot name="granite_payload">
  <link name="granite_payload">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="11.8"/>
      <inertia ixx="0.0125" ixy="0" ixz="0" iyy="0.0125" iyz="0" izz="0.015"/>
    </inertial>
    <visual>
      <geometry><box size="0.24 0.24 0.22"/></geometry>
      <material name="payload_orange"><color rgba="0.90 0.55 0.15 1"/></material>
    </visual>
    <collision name="granite_payload_box">
      <geometry><box size="0.24 0.24 0.22"/></geometry>
    </collision>
  </link>
  <joint name="granite_payload_mount" type="fixed">
    <parent link="grasp_frame"/>
    <child link="granite_payload"/>
    <origin xyz="-0.23892253 -0.30517232 0.02358835" rpy="0 3.14159265358979 0"/>
  </joint>
</robot>
