<?xml version="1.0"?>
<!--
  VALID: floating joints off the chain (written for itasc's test corpus).
  world -odom(floating)-> base_link -j1(revolute z)-> link1 -j2(prismatic x)-> tool
  and an object in the scene: world -box_joint(floating)-> box.
  The chain base_link -> tool (2 DOF) loads; world -> tool has the floating odom on it and is
  refused, naming the file, line and joint.
  Closed form: X_base_tool = Tz(0.2) Rz(q1) Tx(0.1 + q2).
-->
<robot name="good_floating_off_chain">
  <link name="world"/>
  <link name="base_link"/>
  <link name="link1"/>
  <link name="tool"/>
  <link name="box"/>
  <joint name="odom" type="floating">
    <parent link="world"/>
    <child link="base_link"/>
  </joint>
  <joint name="box_joint" type="floating">
    <parent link="world"/>
    <child link="box"/>
    <origin xyz="1 0 0.5" rpy="0 0 0"/>
  </joint>
  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="2" effort="10"/>
  </joint>
  <joint name="j2" type="prismatic">
    <parent link="link1"/>
    <child link="tool"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.5" velocity="0.3" effort="10"/>
  </joint>
</robot>
