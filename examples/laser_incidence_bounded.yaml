# A bounded beam incidence (issue 14 item 4; docs/task-file.md "Outputs", "Bounds"): the paper's
# task with known geometry (laser_tracing_known.yaml) and an upper bound of 20 degrees, at
# priority 1, on the incidence of laser b on the barrel: the angle of its beam from the surface
# normal at the spot (the derived output b.incidence). Without the bound it reaches 30.4 degrees;
# the task's two redundant degrees of freedom keep it within 20 while the four paths are served.
# Measured: b.incidence at most 20.0011 degrees (the velocity damper's first-order Euler step),
# the bound active in 5478 of 16001 cycles, x^a, y^a, x^b, alpha^b within 2.2e-5 of their paths
# after 1 s, nothing scaled. Bounding both lasers at once (a at 12, b at 25 degrees) exhausts the
# redundancy where both are active: the paths then lose up to 21 mm (docs/design.md 11d).
name: laser_incidence_bounded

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
  - {name: inc_b, output: b.incidence, bounds_deg: [null, 20], bounds_gain: 20}   # priority 1

simulation: {dt: 0.001, duration: 16}
