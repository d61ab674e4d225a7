<?xml version="1.0"?>
<!--
  VALID: velocity="0" where real files put it (written for itasc's test corpus).
  Chain base -> tool: revolute j1 (velocity 1.5), continuous j2 with <limit velocity="0">
  (no limit given: unlimited, with a warning), fixed tool_mount with <limit velocity="0">.
  Off the chain: revolute finger with velocity="0" (accepted, not used).
  Geometry: j1 about z at (0, 0, 0.1); j2 about y at (0, 0, 0.3) in link1; tool at x = 0.2 in link2.
-->
<robot name="good_velocity_zero">
  <link name="base"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="tool"/>
  <link name="finger"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" velocity="1.5" effort="10"/>
  </joint>
  <joint name="j2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit velocity="0" effort="0"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <limit lower="0" upper="0" velocity="0" effort="0"/>
  </joint>
  <joint name="finger_joint" type="revolute">
    <parent link="link1"/>
    <child link="finger"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8" velocity="0" effort="0"/>
  </joint>
</robot>
