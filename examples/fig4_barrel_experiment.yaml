# The paper's experiment (section VI, Fig. 4): the barrel only. Laser b moves back and forth
# along the world y axis at a fixed height, its beam along the world x axis, while the
# estimator estimates the barrel's position (x_u^b, y_u^b) from initial errors of 0.4 m and
# 0.15 m. As on the real robot, q comes from encoders (quantised and noisy) and the change
# of q between cycles (a finite difference of encoder values) drives the predictor (eq. 26).
name: fig4_barrel_experiment

robot:
  urdf: ../models/puma560.urdf
  base: base_link
  tip: flange
  q0: [0.252766, 0.881173, -3.18863, 0.0, -0.834136, 3.394359]

uncertainty:
  - {name: xu_b, value: 1.7, true: 1.3, sigma: 0.4, estimated: true, fading_group: barrel}
  - {name: yu_b, value: 0.15, true: 0.0, sigma: 0.15, estimated: true, fading_group: barrel}

fading: {barrel: 1.12}

objects:
  barrel:                  # o1^b = Tx(x_u) Ty(y_u) C, eq. (9)
    frame: [{tx: xu_b}, {ty: yu_b}, {rpy_deg: [0, -90, 0]}]
  laser_b:                 # on the flange, beam along the flange x axis
    parent: flange
    frame: [{xyz: [0.05, 0, 0.05]}, {rpy_deg: [0, 90, 0]}]
  rail:                    # the laser's start pose in the world: (0.65, 0, 0.65), beam along +x
    frame: [{xyz: [0.65, 0, 0.65]}, {rx_deg: 180}, {ry_deg: 90}]

features:
  b: {type: laser_on_cylinder, o1: barrel, o2: laser_b, radius: 0.285, initial: {x: 0.65, phi: 3.14159, z: 0.8}}
  p: {type: frame_to_frame, o1: rail, o2: laser_b}   # the laser's pose on its rail

constraints:               # a fixed pose but for y of the rail frame (= -y of the world)
  - {name: rail_y, output: p.y, gain: 10, trajectory: {type: sine, amplitude: 0.2, period: 6}}
  - {name: rail_x, output: p.x, gain: 10, trajectory: 0.0}
  - {name: rail_z, output: p.z, gain: 10, trajectory: 0.0}
  - {name: rail_yaw, output: p.yaw, gain: 10, trajectory: 0.0}
  - {name: rail_pitch, output: p.pitch, gain: 10, trajectory: 0.0}
  - {name: rail_roll, output: p.roll, gain: 10, trajectory: 0.0}

measurements:              # the Baumer-like laser distance sensor, 0.5 mm noise
  - {name: z2, of: b.z, sigma: 0.0005, min_range: 0.05, max_range: 2.0}

# The estimator that won the study (docs/estimation.md, "Defaults from the study"): the
# sliding-window smoother with the divergence monitor. The paper's EKF: delete this line.
estimator: {type: smoother, window: 50, iterations: 2, divergence_window: 1000}

simulation:
  dt: 0.001
  duration: 12
  seed: 4
  encoder: {resolution: 1.0e-5, noise: 2.0e-5}   # rad: a 19-bit encoder with some jitter
