# A bounded laser distance (issue 14 item 4; docs/task-file.md "Bounds"): the paper's task with
# known geometry (laser_tracing_known.yaml), plus a path for laser a's distance z^a at priority 2,
# a sine of +-0.06 m about 0.30 m, and the bounds 0.27 <= z^a <= 0.32 m at priority 1 that the
# path would violate in every period. The bounds hold (a velocity damper, gain 20 1/s), the four
# priority-1 constraints (x^a, y^a, x^b, alpha^b) are served throughout, and the priority-2 path is
# followed inside the bounds and scaled where it would leave them (task_scale in log.csv).
# Measured: z^a in [0.270000, 0.320002] m (without the bounds the path takes it over [0.240, 0.360]);
# x^a, y^a, x^b, alpha^b within 2.5e-5 of their paths after 1 s (without the bounds 1.1e-4: the
# Euler step of the faster z^a motion, not the bounds); z^a within 0.040 m of its path, scaled in
# 3607 cycles. (SNS alone, solver.active_set false: 8.5e-5, 0.076 m, 5514 cycles; docs/design.md 11e.)
name: laser_distance_bounded

robot:
  urdf: ../models/puma560.urdf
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
  - {name: za_bounds, output: a.z, bounds: [0.27, 0.32], bounds_gain: 20}   # priority 1
  - {name: za, output: a.z, gain: 10, priority: 2,
     trajectory: {type: sine, amplitude: 0.06, period: 4, offset: 0.30}}

simulation: {dt: 0.001, duration: 16}
