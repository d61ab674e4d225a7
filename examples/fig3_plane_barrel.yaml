# The paper's simulation (section VI, Fig. 3): the laser tracing task of
# laser_tracing_known.yaml while estimating the plane's height and tilt (h^a, alpha^a, beta^a)
# and the barrel's position (x_u^b, y_u^b) from the two laser distances, with the estimator
# that won the study (docs/estimation.md, "Defaults from the study"): the sliding-window
# smoother (50 cycles, 2 Gauss-Newton passes per cycle, fading factors 1.5 for the plane (the
# paper: 1.1) and the paper's 1.12 for the barrel, as weights on old readings) with the
# divergence monitor over 1000 cycles. The paper's own fading EKF: fig3_plane_barrel_paper_ekf.yaml.
# The controller and the estimator see only the estimates; the simulator holds the truth.
name: fig3_plane_barrel

robot:
  urdf: ../models/puma560.urdf
  base: base_link
  tip: flange
  q0: [0.252766, 0.881173, -3.18863, 0.0, -0.834136, 3.394359]

# The estimated uncertainty coordinates (eq. 8, 9, 11): value = initial estimate, true = the
# simulated world, sigma = initial standard deviation. Initial errors as in the paper's
# simulation: 0.3 m, 5 deg, 5 deg, 0.2 m, 0.1 m.
uncertainty:
  - {name: h_a, value: 0.05, true: 0.35, sigma: 0.3, estimated: true, fading_group: plane}
  - {name: alpha_a, value_deg: -2.0, true_deg: 3.0, sigma_deg: 5.0, estimated: true, fading_group: plane}
  - {name: beta_a, value_deg: 3.0, true_deg: -2.0, sigma_deg: 5.0, estimated: true, fading_group: plane}
  - {name: xu_b, value: 1.5, true: 1.3, sigma: 0.2, estimated: true, fading_group: barrel}
  - {name: yu_b, value: 0.1, true: 0.0, sigma: 0.1, estimated: true, fading_group: barrel}

# Fading memory (section VI, after Bar-Shalom): each group's covariance grows by lambda per
# estimator.fading_period (1 s by default), whatever the cycle time. The plane's 1.5 (the
# paper: 1.1) is from the study (docs/estimation.md, "Fading of the plane"): the readings of
# the first second, folded into the smoother's arrival cost at estimates centimetres and
# degrees off, leave a bias that a memory of 10 s (1.1) keeps for seconds, with a covariance
# too small for it; a memory of 2.5 s (1.5) forgets it.
fading: {plane: 1.5, barrel: 1.12}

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
  a: {type: laser_on_plane, o1: plane, o2: laser_a, initial: {x: 0.6, y: 0.0, phi: 3.14159, z: 0.6}}
  b: {type: laser_on_cylinder, o1: barrel, o2: laser_b, radius: 0.285, initial: {x: 0.65, phi: 3.14159, z: 0.565}}

constraints:               # eq. (12) with feedback, eq. (22)
  - {name: xa, output: a.x, gain: 20,
     trajectory: {type: sine, amplitude: 0.10, period: 8, offset: 0.6}}
  - {name: ya, output: a.y, gain: 20,
     trajectory: {type: sine, amplitude: 0.10, period: 4, offset: 0.0}}
  - {name: xb, output: b.x, gain: 20,
     trajectory: {type: sine, amplitude: 0.06, period: 2.6666666666666665, phase: 1.5707963267948966, offset: 0.59}}
  # On the barrel the path stays on one side of the beam's line through the axis
  # (alpha in [0.1, 0.5] rad): there the distance is a first-order function of y_u, and the
  # estimate cannot settle on the mirror image of the truth (for alpha around 0 the distance
  # depends on (y_u - y_beam)^2 only, and a Gaussian filter can lock onto the wrong side).
  - {name: alphab, output: b.alpha, gain: 20,
     trajectory: {type: sine, amplitude: 0.2, period: 8, offset: 0.3}}

measurements:              # eq. (13), (28): the laser distances, Gaussian noise 0.5 mm
  - {name: z1, of: a.z, sigma: 0.0005, min_range: 0.05, max_range: 2.0}
  - {name: z2, of: b.z, sigma: 0.0005, min_range: 0.05, max_range: 2.0}

# The study's winner: re-linearising the last 50 cycles' readings recovers from what the EKF
# cannot, and the monitor restarts the rare run that locks onto a wrong plane (its readings
# gated, its innovations beyond chi^2) from the prior covariance around its mean.
estimator: {type: smoother, window: 50, iterations: 2, divergence_window: 1000}

simulation: {dt: 0.001, duration: 16, seed: 1}
