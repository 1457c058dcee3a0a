<?xml version="1.0"?>
<!--
  NASA Astrobee free-flyer with its perching arm, for rattle6d.
  Figures (not code) from FACTS.md: body inertial = flight-software values
  (astrobee/config/worlds/iss.config), collision boxes and arm masses / limits
  from the public Astrobee description. Primitive shapes only, no meshes.
  Frames: `body` is the Astrobee geometric centre; the arm base is mounted at
  xyz (-0.01, 0, -0.065), rpy (0, pi, 0). `grasp_frame` sits between the
  gripper fingers; payload fragments attach to it.
-->
<robot name="astrobee">
  <link name="body">
    <inertial>
      <origin xyz="0.003713818 -0.000326347 -0.002532192" rpy="0 0 0"/>
      <mass value="9.583788668"/>
      <inertia ixx="0.153427995" ixy="0" ixz="0" iyy="0.14271405" iyz="0" izz="0.162302759"/>
    </inertial>
    <visual>
      <geometry><box size="0.290513 0.151942 0.281129"/></geometry>
      <material name="astrobee_white"><color rgba="0.92 0.92 0.90 1"/></material>
    </visual>
    <collision name="body_box">
      <geometry><box size="0.290513 0.151942 0.281129"/></geometry>
    </collision>
  </link>

  <link name="pmc_left">
    <visual>
      <geometry><box size="0.319199 0.083962 0.319588"/></geometry>
      <material name="pmc_blue"><color rgba="0.20 0.35 0.75 1"/></material>
    </visual>
    <collision name="pmc_left_box">
      <geometry><box size="0.319199 0.083962 0.319588"/></geometry>
    </collision>
  </link>
  <joint name="pmc_left_mount" type="fixed">
    <parent link="body"/>
    <child link="pmc_left"/>
    <origin xyz="0 0.117546 0" rpy="0 0 0"/>
  </joint>

  <link name="pmc_right">
    <visual>
      <geometry><box size="0.319199 0.083962 0.319588"/></geometry>
      <material name="pmc_blue"><color rgba="0.20 0.35 0.75 1"/></material>
    </visual>
    <collision name="pmc_right_box">
      <geometry><box size="0.319199 0.083962 0.319588"/></geometry>
    </collision>
  </link>
  <joint name="pmc_right_mount" type="fixed">
    <parent link="body"/>
    <child link="pmc_right"/>
    <origin xyz="0 -0.117546 0" rpy="0 0 0"/>
  </joint>

  <!-- Perching arm -->
  <link name="arm_base">
    <inertial>
      <origin xyz="0.0 0 0.01" rpy="0 0 0"/>
      <mass value="0.3078"/>
      <inertia ixx="0.00012" ixy="0" ixz="0" iyy="0.00012" iyz="0" izz="0.00013"/>
    </inertial>
    <visual>
      <geometry><box size="0.05 0.06 0.03"/></geometry>
      <material name="arm_grey"><color rgba="0.55 0.55 0.58 1"/></material>
    </visual>
  </link>
  <joint name="arm_mount" type="fixed">
    <parent link="body"/>
    <child link="arm_base"/>
    <origin xyz="-0.01 0 -0.065" rpy="0 3.14159265358979 0"/>
  </joint>

  <link name="arm_proximal_link">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.1623"/>
      <inertia ixx="0.000025" ixy="0" ixz="0" iyy="0.000148" iyz="0" izz="0.000148"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.10 0.03 0.03"/></geometry>
      <material name="arm_grey"><color rgba="0.55 0.55 0.58 1"/></material>
    </visual>
    <collision name="arm_proximal_box">
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.10 0.03 0.03"/></geometry>
    </collision>
  </link>
  <joint name="arm_proximal_joint" type="revolute">
    <parent link="arm_base"/>
    <child link="arm_proximal_link"/>
    <origin xyz="0.02 0 0.02" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0944" upper="1.57079" effort="1.0" velocity="0.12"/>
  </joint>

  <link name="arm_distal_link">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.1033"/>
      <inertia ixx="0.000015" ixy="0" ixz="0" iyy="0.000045" iyz="0" izz="0.000045"/>
    </inertial>
    <visual>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.04 0.03"/></geometry>
      <material name="arm_grey"><color rgba="0.55 0.55 0.58 1"/></material>
    </visual>
    <collision name="arm_distal_box">
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.04 0.03"/></geometry>
    </collision>
  </link>
  <joint name="arm_distal_joint" type="revolute">
    <parent link="arm_proximal_link"/>
    <child link="arm_distal_link"/>
    <origin xyz="0.10 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57079" upper="1.57079" effort="1.0" velocity="0.12"/>
  </joint>

  <!-- Two-finger gripper, each finger a proximal and a distal phalanx -->
  <link name="gripper_left_proximal_link">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="0.000002" ixy="0" ixz="0" iyy="0.000004" iyz="0" izz="0.000004"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.01 0.02"/></geometry>
      <material name="arm_grey"><color rgba="0.55 0.55 0.58 1"/></material>
    </visual>
  </link>
  <joint name="gripper_left_proximal_joint" type="revolute">
    <parent link="arm_distal_link"/>
    <child link="gripper_left_proximal_link"/>
    <origin xyz="0.06 0.012 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.349" upper="0.698" effort="0.1" velocity="0.12"/>
  </joint>
  <link name="gripper_left_distal_link">
    <inertial>
      <origin xyz="0.012 0 0" rpy="0 0 0"/>
      <mass value="0.0116"/>
      <inertia ixx="0.0000005" ixy="0" ixz="0" iyy="0.000001" iyz="0" izz="0.000001"/>
    </inertial>
    <visual>
      <origin xyz="0.012 0 0" rpy="0 0 0"/>
      <geometry><box size="0.025 0.008 0.02"/></geometry>
      <material name="arm_grey"><color rgba="0.55 0.55 0.58 1"/></material>
    </visual>
  </link>
  <joint name="gripper_left_distal_joint" type="revolute">
    <parent link="gripper_left_proximal_link"/>
    <child link="gripper_left_distal_link"/>
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.222" upper="-0.698" effort="0.1" velocity="0.12"/>
  </joint>
  <link name="gripper_right_proximal_link">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="0.000002" ixy="0" ixz="0" iyy="0.000004" iyz="0" izz="0.000004"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.01 0.02"/></geometry>
      <material name="arm_grey"><color rgba="0.55 0.55 0.58 1"/></material>
    </visual>
  </link>
  <joint name="gripper_right_proximal_joint" type="revolute">
    <parent link="arm_distal_link"/>
    <child link="gripper_right_proximal_link"/>
    <origin xyz="0.06 -0.012 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.698" upper="-0.349" effort="0.1" velocity="0.12"/>
  </joint>
  <link name="gripper_right_distal_link">
    <inertial>
      <origin xyz="0.012 0 0" rpy="0 0 0"/>
      <mass value="0.02285"/>
      <inertia ixx="0.000001" ixy="0" ixz="0" iyy="0.000002" iyz="0" izz="0.000002"/>
    </inertial>
    <visual>
      <origin xyz="0.012 0 0" rpy="0 0 0"/>
      <geometry><box size="0.025 0.008 0.02"/></geometry>
      <material name="arm_grey"><color rgba="0.55 0.55 0.58 1"/></material>
    </visual>
  </link>
  <joint name="gripper_right_distal_joint" type="revolute">
    <parent link="gripper_right_proximal_link"/>
    <child link="gripper_right_distal_link"/>
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.698" upper="1.222" effort="0.1" velocity="0.12"/>
  </joint>

  <!-- Grasp frame between the fingertips: payloads attach here -->
  <link name="grasp_frame"/>
  <joint name="grasp_mount" type="fixed">
    <parent link="arm_distal_link"/>
    <child link="grasp_frame"/>
    <origin xyz="0.11 0 0" rpy="0 0 0"/>
  </joint>
</robot>
