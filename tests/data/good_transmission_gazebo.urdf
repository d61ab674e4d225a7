<?xml version="1.0"?>
<!--
  VALID: <transmission>, <gazebo> and ros2_control elements beside the kinematics (written for
  itasc's test corpus; ignored by itasc). base -j1(revolute z, z 0.1)-> link1
  -j2(revolute x, y 0.2, rpy 0.2 0 0)-> link2 -tool_joint(fixed, z 0.1)-> tool.
-->
<robot name="good_transmission_gazebo" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <link name="base"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="1.7" effort="100"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0.2 0" rpy="0.2 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" velocity="1.7" effort="100"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
  <transmission name="j1_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="j1"><hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface></joint>
    <actuator name="j1_motor">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
      <mechanicalReduction>100</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="j2_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="j2"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>
    <actuator name="j2_motor"><mechanicalReduction>50</mechanicalReduction></actuator>
  </transmission>
  <gazebo>
    <plugin name="gazebo_ros_control" filename="libgazebo_ros_control.so">
      <robotNamespace>/itasc_test</robotNamespace>
    </plugin>
  </gazebo>
  <gazebo reference="link1">
    <material>Gazebo/Orange</material>
    <selfCollide>true</selfCollide>
  </gazebo>
  <ros2_control name="itasc_test" type="system">
    <hardware><plugin>mock_components/GenericSystem</plugin></hardware>
    <joint name="j1"><command_interface name="position"/><state_interface name="position"/></joint>
  </ros2_control>
</robot>
