# A desired path that leaves the workspace (hardening): the plane path of
# laser_tracing_known.yaml with an amplitude of 1.2 m in x, far beyond the PUMA's reach
# from this pose. A priority-2 constraint keeps the laser 0.3 m above the plane.
# What happens (and is checked by CTest): the arm follows as far as it can while the status
# reports damping, velocity scaling and joint-position limiting. Stretched towards the
# unreachable path, the plane laser's beam turns past grazing: feature a's loop has no
# solution (loop_failed), a leaves the cycle and is steered back (re-acquiring: its beam turned
# to 60 degrees from the plane's normal) until its path comes back within reach, while the
# barrel's feature b is served throughout and the robot never holds; `itasc run` warns, naming
# feature a and its time spans (docs/design.md "When a loop breaks"). In every cycle the command
# is finite and within the joint velocity and position limits, and every cycle is logged.
#
# Based on the paper's laser tracing task with known geometry (section II, III, IV): two lasers on the
# flange of a PUMA 560 trace two different Lissajous curves, period 8 s, on a plane and on a
# barrel of radius 0.285 m. Four constraints (eq. 12) on x^a, y^a, x^b, alpha^b; the robot has
# two redundant degrees of freedom.
#
# Scene (world w = robot base, z up, floor at z = 0): the flange starts at (0.6, 0, 0.7)
# pointing down; laser a looks down along the flange z axis onto a horizontal plane at
# height 0.35 m (z^a = 0.3 m); laser b looks along the flange x axis (world +x) onto a
# vertical barrel whose axis stands at (1.3, 0).
name: fault_unreachable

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
     trajectory: {type: sine, amplitude: 1.2, period: 8, offset: 0.6}}
  - {name: ya, output: a.y, gain: 20,
     trajectory: {type: sine, amplitude: 0.10, period: 4, offset: 0.0}}
  - {name: xb, output: b.x, gain: 20,
     trajectory: {type: sine, amplitude: 0.06, period: 2.6666666666666665, phase: 1.5707963267948966, offset: 0.59}}
  - {name: alphab, output: b.alpha, gain: 20,
     trajectory: {type: sine, amplitude: 0.25, period: 8, offset: 0.0}}

  # Keep the laser 0.3 m above the plane with the redundancy, or the stretched arm would
  # lower it onto the plane (z^a = 0: the loop has no solution and the robot holds).
  - {name: za, output: a.z, priority: 2, gain: 10, trajectory: 0.3}

simulation: {dt: 0.001, duration: 16}
