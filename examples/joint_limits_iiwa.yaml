# Joint limits inside the solver on the 7-DOF arm (issue: real robots): the laser tracing task
# of laser_tracing_iiwa.yaml with two joints' ranges narrowed in a copy of the model
# (models/iiwa7_narrow_joints35.urdf): joint3 to [-0.05, 0.03] rad and joint5 to [-0.1, 0.12]
# rad, where the paths need joint3 from -0.091 to 0.057 and joint5 from -0.251 to 0.277 rad.
# The four path constraints (x^a, y^a, x^b, alpha^b) leave three degrees of freedom of the
# arm; the limits take up to two of them. Position limits become bounds on qdot with a braking
# distance (robot.acceleration_limits, 10 rad/s^2 by default) and the margin
# runtime.joint_limit_margin: q stays in [lower, upper], the paths are served by the other
# joints, and a level the bounds cannot serve would be scaled and reported (task_scaled).
# Checked from log.csv by tests/examples/check_bounds.py (examples/CMakeLists.txt).
#
# Scene as laser_tracing_iiwa.yaml: the flange starts at (0.6, 0, 0.7) pointing down; laser a
# looks down onto a horizontal plane at height 0.35 m; laser b looks along world +x onto a
# vertical barrel (R = 0.285 m) whose axis stands at (1.3, 0).
name: joint_limits_iiwa

robot:
  urdf: ../models/iiwa7_narrow_joints35.urdf
  base: base_link
  tip: flange
  q0: [0.0, 0.534370, 0.0, -0.771973, 0.0, 1.835249, 0.0]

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
    frame: [{xyz: [-0.05, 0, 0.05]}, {rpy_deg: [0, -90, 0]}]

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

simulation: {dt: 0.001, duration: 16}
