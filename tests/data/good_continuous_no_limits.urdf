<?xml version="1.0"?>
<!--
  VALID: continuous joints without <limit> (written for itasc's test corpus): unbounded, no
  velocity limit (a warning each). A rotating table: base -spin(continuous z, at z 0.1)-> table
  -tilt(continuous x, at y 0.2 rpy 0.1 0.2 0.3)-> plate -mount(fixed, z 0.05)-> tool.
-->
<robot name="good_continuous_no_limits">
  <link name="base"/>
  <link name="table"/>
  <link name="plate"/>
  <link name="tool"/>
  <joint name="spin" type="continuous">
    <parent link="base"/>
    <child link="table"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="tilt" type="continuous">
    <parent link="table"/>
    <child link="plate"/>
    <origin xyz="0 0.2 0" rpy="0.1 0.2 0.3"/>
    <axis xyz="1 0 0"/>
  </joint>
  <joint name="mount" type="fixed">
    <parent link="plate"/>
    <child link="tool"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
</robot>
