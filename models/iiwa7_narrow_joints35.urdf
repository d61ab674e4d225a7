<?xml version="1.0"?>
<!--
  A copy of iiwa7.urdf (below) with the ranges of joint3 narrowed to [-0.05, 0.03] rad and of
  joint5 to [-0.1, 0.12] rad (iiwa7.urdf gives +-2.967 for both): the model of
  examples/joint_limits_iiwa.yaml, whose Lissajous paths need joint3 from -0.091 to 0.057 rad
  and joint5 from -0.251 to 0.277 rad (laser_tracing_iiwa's run). The 7-DOF arm has one degree
  of freedom beyond the four path constraints, and loses two to the limits.
-->
<!--
  7-DOF arm with the kinematics of the KUKA LBR iiwa 14 R820 (kinematic model only,
  no inertial data; simple visuals for itasc view).

  Kinematics: standard (distal) Denavit-Hartenberg parameters built from the published
    link dimensions (KUKA LBR iiwa specification / dimension drawing:
    base-shoulder 360 mm, shoulder-elbow 420 mm, elbow-wrist 400 mm, wrist-flange 126 mm),
    as used e.g. in C. Faria, F. Ferreira, W. Erlhagen, S. Monteiro, E. Bicho,
    "Position-based kinematics for 7-DoF serial manipulators with global configuration
    control, joint limit and singularity avoidance", Mechanism and Machine Theory 121
    (2018) 317-334.
      i        1      2     3      4      5      6     7
      a [m]    0      0     0      0      0      0     0
      d [m]    0.36   0     0.42   0      0.40   0     0.126
      alpha    -pi/2  pi/2  pi/2   -pi/2  -pi/2  pi/2  0
    q = 0 is the stretched, vertical configuration (flange at z = 1.306 m).

  Encoding: link frame "link<k>" is DH frame k-1 rotated by q_k about its z axis.
    joint1 origin = identity (relative to link0);
    joint<i+1> origin = Tz(d_i) Tx(a_i) Rx(alpha_i) = xyz="a_i 0 d_i" rpy="alpha_i 0 0";
    flange_joint origin = Tz(d7) Tx(a7) Rx(alpha7),
  so  T(link0 -> flange) = prod_i Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i).
  base_link -> link0 is the identity (base_joint).

  Position limits: +-170, +-120, +-170, +-120, +-170, +-120, +-175 degrees (KUKA spec;
    identical for the iiwa 7 R800 and iiwa 14 R820).
  Velocity limits 1.71, 1.71, 1.75, 2.27, 2.44, 3.14, 3.14 rad/s are (rounded)
    98, 98, 100, 130, 140, 180, 180 deg/s, the axis speeds KUKA lists for the LBR iiwa
    7 R800; the iiwa 14 R820 is slower (85, 85, 100, 75, 130, 135, 135 deg/s).
  Effort limits 320, 320, 176, 176, 110, 40, 40 N m: maximum axis torques of the
    LBR iiwa 14 R820 (KUKA LBR iiwa brochure).
-->
<robot name="iiwa7">
  <material name="housing"><color rgba="0.29 0.35 0.44 1"/></material>
  <material name="link"><color rgba="0.62 0.67 0.74 1"/></material>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.3 0.3 0.02"/></geometry>
      <material name="housing"/>
    </visual>
  </link>
  <link name="link0"/>
  <link name="link1">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.16"/></geometry>
      <material name="housing"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.18" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.36"/></geometry>
      <material name="link"/>
    </visual>
  </link>
  <link name="link2">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.16"/></geometry>
      <material name="housing"/>
    </visual>
  </link>
  <link name="link3">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.15"/></geometry>
      <material name="housing"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.21" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.42"/></geometry>
      <material name="link"/>
    </visual>
  </link>
  <link name="link4">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.15"/></geometry>
      <material name="housing"/>
    </visual>
  </link>
  <link name="link5">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14"/></geometry>
      <material name="housing"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.4"/></geometry>
      <material name="link"/>
    </visual>
  </link>
  <link name="link6">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
      <material name="housing"/>
    </visual>
  </link>
  <link name="link7">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="housing"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.063" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.126"/></geometry>
      <material name="link"/>
    </visual>
  </link>
  <link name="flange">
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.01"/></geometry>
      <material name="housing"/>
    </visual>
  </link>

  <joint name="base_joint" type="fixed">
    <parent link="base_link"/>
    <child link="link0"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="joint1" type="revolute">
    <parent link="link0"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="1.71" effort="320"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.36" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="1.71" effort="320"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.05" upper="0.03" velocity="1.75" effort="176"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.42" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="2.27" effort="176"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.12" velocity="2.44" effort="110"/>
  </joint>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.4" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="3.14" effort="40"/>
  </joint>
  <joint name="joint7" type="revolute">
    <parent link="link6"/>
    <child link="link7"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543261909900767" upper="3.0543261909900767" velocity="3.14" effort="40"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="link7"/>
    <child link="flange"/>
    <origin xyz="0 0 0.126" rpy="0 0 0"/>
  </joint>
</robot>
