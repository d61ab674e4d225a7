<?xml version="1.0"?>
<!--
  VALID, with warnings: revolute and prismatic joints whose range is one point (written for
  itasc's test corpus). URDF reads a missing lower or upper as 0, so a <limit> that gives only
  effort and velocity, common in hand-written files, locks the joint at 0; the solver keeps it
  there. Chain base -> tool: revolute j1 with lower="-1" upper="1" (fine), revolute j2 with a
  <limit> that has no lower and upper (read [0, 0]), prismatic j3 with lower = upper = 0.05.
  Geometry: j1 about z at (0, 0, 0.1); j2 about y at (0, 0, 0.3) in link1; j3 along x at
  (0.2, 0, 0) in link2; tool at x = 0.1 in link3.
-->
<robot name="good_zero_range">
  <link name="base"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="10"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit velocity="1" effort="10"/>
  </joint>
  <joint name="j3" type="prismatic">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.05" upper="0.05" velocity="0.5" effort="10"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="link3"/>
    <child link="tool"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
</robot>
