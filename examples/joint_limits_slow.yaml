# Velocity limits inside the solver: joint_limits.yaml with every velocity limit at 0.12 of the
# URDF's (0.24 rad/s for joints 1-3, 0.48 rad/s for 4-6), slower than the paths need: the
# level is scaled wherever it cannot be served (task_scale < 1 in log.csv, each such cycle
# degraded), and |qdot| never exceeds its limit. The rest as in joint_limits.yaml:
#
# Joint limits inside the solver: laser_tracing_known.yaml on a PUMA 560 whose joint4 range is
# narrowed to [-0.1, 0.15] rad (models/puma560_narrow_joint4.urdf; the paths need -0.22 to
# 0.28 rad of it when joint4 is free). The four constraints leave two redundant degrees of
# freedom: while they can, the other joints serve the paths in joint4's place (it is held at
# its bound, braking at robot.acceleration_limits to stop runtime.joint_limit_margin inside
# it); where they cannot, the level is scaled (task_scale < 1 in log.csv), the spots slow on
# their paths instead of leaving them. Checked from log.csv: q within the limits, the paths
# served where task_scale = 1, the scaling reported.
#
# (From laser_tracing_known.yaml:) two lasers on the flange of a PUMA 560 trace two different
# Lissajous curves, period 8 s, on a plane and on a barrel of radius 0.285 m. Four constraints
# (eq. 12) on x^a, y^a, x^b, alpha^b.
#
# Scene (world w = robot base, z up, floor at z = 0): the flange starts at (0.6, 0, 0.7)
# pointing down; laser a looks down along the flange z axis onto a horizontal plane at
# height 0.35 m (z^a = 0.3 m); laser b looks along the flange x axis (world +x) onto a
# vertical barrel whose axis stands at (1.3, 0).
name: joint_limits_slow

robot:
  urdf: ../models/puma560_narrow_joint4.urdf
  acceleration_limits: 10
  base: base_link
  tip: flange
  q0: [0.252766, 0.881173, -3.18863, 0.0, -0.834136, 3.394359]

uncertainty:               # here all known: the model equals the world
  - {name: h_a, value: 0.35}
  - {name: alpha_a, value: 0.0}
  - {name: beta_a, value: 0.0}
  - {name: xu_b, value: 1.3}
  - {name: yu_b, value: 0.0}

objects:
  plane:                   # o1^a = Tz(h) Rx(alpha) Ry(beta), eq. (8); z along the normal, up
    frame: [{tz: h_a}, {rx: alpha_a}, {ry: beta_a}]
  barrel:                  # o1^b = Tx(x_u) Ty(y_u) C, eq. (9); x along the (vertical) axis,
    frame: [{tx: xu_b}, {ty: yu_b}, {rpy_deg: [0, -90, 0]}]   # z towards the robot
  laser_a:                 # o2^a on the flange; z along the beam (flange z)
    parent: flange
    frame: [{xyz: [0, 0, 0.05]}]
  laser_b:                 # o2^b on the flange; z along the beam = flange x
    parent: flange
    frame: [{xyz: [0.05, 0, 0.05]}, {rpy_deg: [0, 90, 0]}]

features:
  a: {type: laser_on_plane, o1: plane, o2: laser_a, initial: {x: 0.6, y: 0.0, phi: 3.14159, z: 0.3}}
  b: {type: laser_on_cylinder, o1: barrel, o2: laser_b, radius: 0.285, initial: {x: 0.65, phi: 3.14159, z: 0.365}}

constraints:               # eq. (12) with feedback, eq. (22)
  - {name: xa, output: a.x, gain: 20,
     trajectory: {type: sine, amplitude: 0.10, period: 8, offset: 0.6}}
  - {name: ya, output: a.y, gain: 20,
     trajectory: {type: sine, amplitude: 0.10, period: 4, offset: 0.0}}
  - {name: xb, output: b.x, gain: 20,
     trajectory: {type: sine, amplitude: 0.06, period: 2.6666666666666665, phase: 1.5707963267948966, offset: 0.59}}
  - {name: alphab, output: b.alpha, gain: 20,
     trajectory: {type: sine, amplitude: 0.25, period: 8, offset: 0.0}}

solver: {velocity_limit_factor: 0.12}   # slow joints: the paths need more, the levels are scaled

runtime: {limit_joint_positions: true, joint_limit_margin: 0.01}

simulation: {dt: 0.001, duration: 16}
