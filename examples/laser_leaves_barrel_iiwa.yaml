# The path that leaves the barrel (laser_leaves_barrel.yaml) on the 7-DOF KUKA LBR iiwa-like arm
# of laser_tracing_iiwa.yaml: the barrel path's alpha amplitude raised from 0.25 to 1.5 rad, so
# that the desired spot runs past the barrel's silhouette and comes back, twice in each period
# of 8 s. What differs from the PUMA (docs/design.md "When a loop breaks"):
#  * the beam grazes the barrel for a few cycles before it misses it; there the spot's
#    coordinates, and the rows of b's constraints, grow without bound (row norms up to 4e6),
#    so b is lost as soon as its loop closes near that singularity, not only once it fails
#    (solving with those rows stepped qdot by 0.098 rad/s);
#  * while b is steered back its spot drifts 0.33 m along the axis from its path: it rejoins
#    the path at runtime.rejoin_speed, not over rejoin_time alone.
# Checked from log.csv by CTest, as laser_leaves_barrel: never held, the plane's true-spot RMS
# within 10% of the nominal run's (laser_tracing_iiwa), b re-acquired within 0.5 s each time
# its desired path comes back in view, no step of qdot above 0.02 rad/s in a cycle.

name: laser_leaves_barrel_iiwa

robot:
  urdf: ../models/iiwa7.urdf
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
     trajectory: {type: sine, amplitude: 1.5, period: 8, offset: 0.0}}

simulation: {dt: 0.001, duration: 16}
