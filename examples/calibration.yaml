# External calibration of the lasers (section III-C, eq. 10): while both lasers trace their
# paths on a plane and a barrel of known pose, the estimator estimates the five mounting
# parameters of each laser (x_l, y_l, z_l, phi_l, theta_l) from the two laser distances.
name: calibration

robot:
  urdf: ../models/puma560.urdf
  base: base_link
  tip: flange
  q0: [0.252766, 0.881173, -3.18863, 0.0, -0.834136, 3.394359]

uncertainty:
  # The surfaces are known (calibrated beforehand).
  - {name: h_a, value: 0.35}
  - {name: alpha_a, value: 0.0}
  - {name: beta_a, value: 0.0}
  - {name: xu_b, value: 1.3}
  - {name: yu_b, value: 0.0}
  # The mountings of both lasers on the flange, eq. (10): X_EE_O2 = Tx Ty Tz C Rx(phi_l) Ry(theta_l),
  # C the nominal rotation that puts z along the beam (identity for laser a). The two angles
  # tilt the beam about the laser's own x and y axes; placed before C (as Tx Ty Tz Rx Ry C)
  # they would turn laser b about its own beam, which no distance reading can see.
  # value = nominal (the drawing), true = the real mounting, sigma = the mounting tolerance.
  - {name: xl_a, value: 0.0, true: 0.004, sigma: 0.005, estimated: true}
  - {name: yl_a, value: 0.0, true: -0.003, sigma: 0.005, estimated: true}
  - {name: zl_a, value: 0.05, true: 0.053, sigma: 0.005, estimated: true}
  - {name: phil_a, value: 0.0, true_deg: 1.0, sigma_deg: 1.5, estimated: true}
  - {name: thetal_a, value: 0.0, true_deg: -0.8, sigma_deg: 1.5, estimated: true}
  - {name: xl_b, value: 0.05, true: 0.047, sigma: 0.005, estimated: true}
  - {name: yl_b, value: 0.0, true: 0.004, sigma: 0.005, estimated: true}
  - {name: zl_b, value: 0.05, true: 0.046, sigma: 0.005, estimated: true}
  - {name: phil_b, value: 0.0, true_deg: -1.2, sigma_deg: 1.5, estimated: true}
  - {name: thetal_b, value: 0.0, true_deg: 0.7, sigma_deg: 1.5, estimated: true}

objects:
  plane:                   # o1^a = Tz(h) Rx(alpha) Ry(beta), eq. (8); z along the normal, up
    frame: [{tz: h_a}, {rx: alpha_a}, {ry: beta_a}]
  barrel:                  # o1^b = Tx(x_u) Ty(y_u) C, eq. (9); x along the (vertical) axis,
    frame: [{tx: xu_b}, {ty: yu_b}, {rpy_deg: [0, -90, 0]}]   # z towards the robot
  laser_a:                 # o2^a on the flange; z along the beam (nominally the flange z)
    parent: flange
    frame: [{tx: xl_a}, {ty: yl_a}, {tz: zl_a}, {rx: phil_a}, {ry: thetal_a}]
  laser_b:                 # o2^b on the flange; z along the beam (nominally the flange x)
    parent: flange
    frame: [{tx: xl_b}, {ty: yl_b}, {tz: zl_b}, {rpy_deg: [0, 90, 0]}, {rx: phil_b}, {ry: thetal_b}]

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

  # Excitation in the redundancy (priority 2): the tool tilts about two axes, so that every
  # mounting parameter changes the readings in some part of the motion.
  - {name: tilt_phi, output: a.phi, priority: 2, gain: 10,
     trajectory: {type: sine, amplitude: 0.25, period: 5, offset: 3.141592653589793}}
  - {name: tilt_theta, output: a.theta, priority: 2, gain: 10,
     trajectory: {type: sine, amplitude: 0.25, period: 7}}

measurements:
  - {name: z1, of: a.z, sigma: 0.0005, min_range: 0.05, max_range: 2.0}
  - {name: z2, of: b.z, sigma: 0.0005, min_range: 0.05, max_range: 2.0}

# The estimator that won the study (docs/estimation.md, "Defaults from the study"): the
# sliding-window smoother with the divergence monitor. The paper's EKF: delete this line.
estimator: {type: smoother, window: 50, iterations: 2, divergence_window: 1000}

simulation: {dt: 0.001, duration: 30, seed: 2}
