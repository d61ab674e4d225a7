<?xml version="1.0"?>
<!--
  VALID: mimic joints on and off the chain (written for itasc's test corpus).
  Chain base -> tool, 6 movable joints, 3 joint coordinates (j1, j3, j5):
    j1 revolute z  at z 0.1              limits [-2, 2], velocity 2
    j2 revolute y  at z 0.3              mimic j1: q2 = -0.5 q1 + 0.1; limits [-0.8, 1.2], velocity 0.5
    j3 prismatic x at x 0.2              limits [0, 0.3], velocity 0.2
    j4 revolute x  at z 0.1, rpy .3 0 0  mimic j2 (a mimic of a mimic): q4 = 2 q2 - 0.3 = -q1 - 0.1
    j5 continuous about (0.6 0 0.8)      no <limit>
    j6 prismatic z at y 0.05             mimic j3 (multiplier 1, offset 0); limits [0, 1], velocity 0.1
    tool fixed at z 0.07
  Off the chain: finger (revolute, mimics j1) and finger2 (mimics finger, on link1).
  Folded limits: j1 in [-2, 1.8] (from j2: q1 in [-2.2, 1.8]), velocity min(2, 0.5 / 0.5) = 1;
  j3 velocity min(0.2, 0.1) = 0.1.
-->
<robot name="good_mimic">
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="l3"/>
  <link name="l4"/>
  <link name="l5"/>
  <link name="l6"/>
  <link name="tool"/>
  <link name="finger"/>
  <link name="finger2"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" velocity="2" effort="10"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="1.2" velocity="0.5" effort="10"/>
    <mimic joint="j1" multiplier="-0.5" offset="0.1"/>
  </joint>
  <joint name="j3" type="prismatic">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.3" velocity="0.2" effort="10"/>
  </joint>
  <joint name="j4" type="continuous">
    <parent link="l3"/>
    <child link="l4"/>
    <origin xyz="0 0 0.1" rpy="0.3 0 0"/>
    <axis xyz="1 0 0"/>
    <mimic joint="j2" multiplier="2" offset="-0.3"/>
  </joint>
  <joint name="j5" type="continuous">
    <parent link="l4"/>
    <child link="l5"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0.6 0 0.8"/>
  </joint>
  <joint name="j6" type="prismatic">
    <parent link="l5"/>
    <child link="l6"/>
    <origin xyz="0 0.05 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="1" velocity="0.1" effort="10"/>
    <mimic joint="j3"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="l6"/>
    <child link="tool"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
  </joint>
  <joint name="finger_joint" type="revolute">
    <parent link="l1"/>
    <child link="finger"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8" velocity="0" effort="0"/>
    <mimic joint="j1" multiplier="0.4"/>
  </joint>
  <joint name="finger2_joint" type="revolute">
    <parent link="l1"/>
    <child link="finger2"/>
    <origin xyz="-0.05 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0" velocity="1" effort="0"/>
    <mimic joint="finger_joint" multiplier="-1"/>
  </joint>
</robot>
