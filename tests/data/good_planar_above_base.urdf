<?xml version="1.0"?>
<!--
  VALID: a mobile base on a planar joint above the arm's base (written for itasc's test corpus).
  odom -base_planar(planar)-> mobile_base -arm_mount(fixed, z 0.4, yaw pi/2)-> arm_base
  -shoulder(revolute y)-> upper_arm -elbow(revolute y, x 0.3)-> forearm -wrist_fixed(x 0.25)-> tool.
  The chain arm_base -> tool (2 DOF, a planar 2R arm in x-z) loads; odom -> tool is refused.
  Closed form in arm_base (rotation about y by q: x' = x cos q + z sin q, z' = -x sin q + z cos q):
  tool at (0.3 cos q1 + 0.25 cos(q1 + q2), 0, -0.3 sin q1 - 0.25 sin(q1 + q2)).
-->
<robot name="good_planar_above_base">
  <link name="odom"/>
  <link name="mobile_base"/>
  <link name="arm_base"/>
  <link name="upper_arm"/>
  <link name="forearm"/>
  <link name="tool"/>
  <joint name="base_planar" type="planar">
    <parent link="odom"/>
    <child link="mobile_base"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="arm_mount" type="fixed">
    <parent link="mobile_base"/>
    <child link="arm_base"/>
    <origin xyz="0 0 0.4" rpy="0 0 1.5707963267948966"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="arm_base"/>
    <child link="upper_arm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" velocity="1" effort="10"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" velocity="1" effort="10"/>
  </joint>
  <joint name="wrist_fixed" type="fixed">
    <parent link="forearm"/>
    <child link="tool"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
  </joint>
</robot>
