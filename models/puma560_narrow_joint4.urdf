<?xml version="1.0"?>
<!--
  Unimation PUMA 560, kinematic model (no inertial data; simple visuals for itasc view), with the range of joint4
  narrowed to [-0.1, 0.15] rad (the URDF puma560.urdf gives [-1.92, 2.97]): a copy for
  examples/joint_limits.yaml, whose Lissajous paths need joint4 from -0.22 to 0.28 rad.

  Kinematics: standard (distal) Denavit-Hartenberg parameters of
    P. Corke, Robotics Toolbox, mdl_puma560 (MATLAB) / models.DH.Puma560 (Python),
    which take them from
      B. Armstrong, O. Khatib, J. Burdick, "The explicit dynamic model and inertial
      parameters of the PUMA 560 arm", Proc. IEEE ICRA 1986, pp. 510-518, and
      P. Corke, B. Armstrong-Helouvry, "A search for consensus among model parameters
      reported for the PUMA 560 robot", Proc. IEEE ICRA 1994, pp. 1608-1613.
      i        1       2       3        4       5       6
      a [m]    0       0.4318  0.0203   0       0       0
      d [m]    0       0       0.15005  0.4318  0       0
      alpha    pi/2    0       -pi/2    pi/2    -pi/2   0
    Zero configuration q = 0 is Corke's "qz" (L-shaped pose).

  Encoding: link frame "link<k>" is DH frame k-1 rotated by q_k about its z axis.
    joint1 origin = identity (relative to link0);
    joint<i+1> origin = Tz(d_i) Tx(a_i) Rx(alpha_i) = xyz="a_i 0 d_i" rpy="alpha_i 0 0";
    flange_joint origin = Tz(d6) Tx(a6) Rx(alpha6) (here identity),
  so  T(link0 -> flange) = prod_i Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i).

  Pedestal: base_link is on the floor (world z = 0); the fixed joint "pedestal" lifts
    link0 (the DH base frame, on the shoulder axis) by 0.672 m, the mounting-surface to
    shoulder-axis height used in Corke's Python Robotics Toolbox model (Puma560.py).

  Position limits: Corke's qlim (which he takes from Wang and Chen, "A combined
    optimization method for solving the inverse kinematics problem of mechanical
    manipulators", IEEE Trans. Robotics and Automation 7(4), 1991):
    [-160,160], [-45,225], [-225,45], [-110,170], [-100,100], [-266,266] degrees.
  Velocity limits (2.0 rad/s for joints 1-3, 4.0 rad/s for joints 4-6) and effort
    limits (100) are REPRESENTATIVE placeholder values, NOT taken from the datasheet.
-->
<robot name="puma560">
  <material name="housing"><color rgba="0.29 0.35 0.44 1"/></material>
  <material name="link"><color rgba="0.62 0.67 0.74 1"/></material>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.281" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.562"/></geometry>
      <material name="link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.4 0.4 0.02"/></geometry>
      <material name="housing"/>
    </visual>
  </link>
  <link name="link0"/>
  <link name="link1">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.22"/></geometry>
      <material name="housing"/>
    </visual>
  </link>
  <link name="link2">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.2"/></geometry>
      <material name="housing"/>
    </visual>
    <visual>
      <origin xyz="0.2159 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.055" length="0.4318"/></geometry>
      <material name="link"/>
    </visual>
  </link>
  <link name="link3">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14"/></geometry>
      <material name="housing"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.075025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.15005"/></geometry>
      <material name="link"/>
    </visual>
    <visual>
      <origin xyz="0.01015 0 0.15005" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="0.0203"/></geometry>
      <material name="link"/>
    </visual>
  </link>
  <link name="link4">
    <visual>
      <origin xyz="0 0 0.2159" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.4318"/></geometry>
      <material name="link"/>
    </visual>
  </link>
  <link name="link5">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.09"/></geometry>
      <material name="housing"/>
    </visual>
  </link>
  <link name="link6">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.05"/></geometry>
      <material name="housing"/>
    </visual>
  </link>
  <link name="flange">
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.01"/></geometry>
      <material name="housing"/>
    </visual>
  </link>

  <joint name="pedestal" type="fixed">
    <parent link="base_link"/>
    <child link="link0"/>
    <origin xyz="0 0 0.672" rpy="0 0 0"/>
  </joint>
  <joint name="joint1" type="revolute">
    <parent link="link0"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.792526803190927" upper="2.792526803190927" velocity="2" effort="100"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="3.9269908169872414" velocity="2" effort="100"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4318 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.9269908169872414" upper="0.7853981633974483" velocity="2" effort="100"/>
  </joint>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0203 0 0.15005" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.15" velocity="4" effort="100"/>
  </joint>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.4318" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7453292519943295" upper="1.7453292519943295" velocity="4" effort="100"/>
  </joint>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.642575810304916" upper="4.642575810304916" velocity="4" effort="100"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="link6"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
