# FAULT: solver.dual_bound is not a boolean.
# Otherwise valid: examples/laser_tracing_known.yaml reduced to laser a on the plane.

name: small_laser_task

robot:
  urdf: ../../../models/puma560.urdf
  base: base_link
  tip: flange
  q0: [0.252766, 0.881173, -3.18863, 0.0, -0.834136, 3.394359]

uncertainty:
  - {name: h_a, value: 0.35}
  - {name: alpha_a, value: 0.0}

objects:
  plane:
    frame: [{tz: h_a}, {rx: alpha_a}]
  laser_a:
    parent: flange
    frame: [{xyz: [0, 0, 0.05]}]

features:
  a:
    type: laser_on_plane
    o1: plane
    o2: laser_a
    initial: {x: 0.6, y: 0.0, phi: 3.14159, z: 0.3}

constraints:
  - name: xa
    output: a.x
    gain: 20
    trajectory: {type: sine, amplitude: 0.10, period: 8, offset: 0.6}
  - name: ya
    output: a.y
    gain: 20
    trajectory: {type: sine, amplitude: 0.10, period: 4, offset: 0.0}

solver: {dual_bound: seldom}

simulation: {dt: 0.001, duration: 2}
