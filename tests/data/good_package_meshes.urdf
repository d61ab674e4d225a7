<?xml version="1.0"?>
<!--
  VALID: links with visual, collision and inertial elements whose meshes are package:// URIs
  (written for itasc's test corpus; no mesh file exists or is opened: itasc is kinematic only).
  base -j1(revolute z, z 0.15)-> link1 -j2(revolute y, z 0.25, rpy 0 0.3 0)-> link2
  -j3(prismatic z, z 0.2)-> flange.
-->
<robot name="good_package_meshes">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <link name="base">
    <visual>
      <geometry><mesh filename="package://itasc_test_description/meshes/base.dae"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <geometry><mesh filename="package://itasc_test_description/meshes/base.stl" scale="0.001 0.001 0.001"/></geometry>
    </collision>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><mesh filename="package://itasc_test_description/meshes/link1.dae"/></geometry>
      <material name="orange"><color rgba="1 0.5 0 1"/></material>
    </visual>
    <collision>
      <geometry><cylinder radius="0.05" length="0.2"/></geometry>
    </collision>
  </link>
  <link name="link2">
    <visual>
      <geometry><mesh filename="package://itasc_test_description/meshes/link2.stl"/></geometry>
    </visual>
    <collision>
      <geometry><box size="0.05 0.05 0.2"/></geometry>
    </collision>
  </link>
  <link name="flange">
    <visual>
      <geometry><sphere radius="0.02"/></geometry>
    </visual>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="2" effort="50"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.25" rpy="0 0.3 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" velocity="2" effort="50"/>
    <safety_controller soft_lower_limit="-1.9" soft_upper_limit="1.9" k_position="100" k_velocity="10"/>
  </joint>
  <joint name="j3" type="prismatic">
    <parent link="link2"/>
    <child link="flange"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.1" velocity="0.1" effort="50"/>
    <calibration rising="0.0"/>
  </joint>
</robot>
