#pragma once
// Tasks for the tests, written as YAML so they exercise the same path users take.

#include <random>
#include <string>

#include "itasc/io/task_file.hpp"
#include "test_util.hpp"

namespace itasc::test {

inline TaskFile taskFromYaml(const std::string& yaml) {
  return parseTaskFile(yaml, "<test>", sourceDir() + "/examples");
}

/// A random state near the task's start: q = q0 + 0.15 U(-1, 1) per joint, chi_u = its values
/// + 0.02 U(-1, 1) per coordinate.
inline void drawNearStart(const Task& t, std::mt19937& rng, Eigen::VectorXd& q, Eigen::VectorXd& chiu) {
  std::uniform_real_distribution<double> u(-1, 1);
  q = t.q0;
  for (int i = 0; i < t.numJoints(); ++i) q[i] += 0.15 * u(rng);
  chiu = t.uncertaintyValues();
  for (int i = 0; i < t.numUncertain(); ++i) chiu[i] += 0.02 * u(rng);
}

/// The laser scene of examples/laser_tracing_known.yaml, with every geometric parameter an
/// uncertainty coordinate (plane, barrel, both laser mountings as in eq. 10), plus a
/// frame-to-frame feature from link3 to the flange, a custom VKC and a point-to-point distance
/// (the worked example of a new kind), for test batteries.
inline std::string allFeaturesYaml(bool estimated = false) {
  const std::string e = estimated ? ", estimated: true, sigma: 0.01" : "";
  return R"(
robot:
  urdf: ../models/puma560.urdf
  q0: [0.252766, 0.881173, -3.18863, 0.0, -0.834136, 3.394359]
uncertainty:
  - {name: h_a, value: 0.35)" + e + R"(}
  - {name: alpha_a, value: 0.03)" + e + R"(}
  - {name: beta_a, value: -0.02)" + e + R"(}
  - {name: xu_b, value: 1.3)" + e + R"(}
  - {name: yu_b, value: 0.02)" + e + R"(}
  - {name: xl_a, value: 0.0)" + e + R"(}
  - {name: yl_a, value: 0.0)" + e + R"(}
  - {name: zl_a, value: 0.05)" + e + R"(}
  - {name: phil_a, value: 0.01)" + e + R"(}
  - {name: thetal_a, value: -0.01)" + e + R"(}
  - {name: xl_b, value: 0.05)" + e + R"(}
  - {name: zl_b, value: 0.05)" + e + R"(}
  - {name: thetal_b, value: 1.5707963267948966)" + e + R"(}
objects:
  plane: {frame: [{tz: h_a}, {rx: alpha_a}, {ry: beta_a}]}
  barrel: {frame: [{tx: xu_b}, {ty: yu_b}, {rpy_deg: [0, -90, 0]}]}
  laser_a: {parent: flange, frame: [{tx: xl_a}, {ty: yl_a}, {tz: zl_a}, {rx: phil_a}, {ry: thetal_a}]}
  laser_b: {parent: flange, frame: [{tx: xl_b}, {tz: zl_b}, {ry: thetal_b}]}
  elbow: {parent: link3, frame: [{xyz: [0.1, 0.2, 0.0]}]}
  tool: {parent: flange, frame: [{xyz: [0.0, 0.0, 0.1]}, {rpy: [0.2, 0.1, -0.3]}]}
features:
  a: {type: laser_on_plane, o1: plane, o2: laser_a, initial: {x: 0.6, phi: 3.14159, z: 0.3}}
  b: {type: laser_on_cylinder, o1: barrel, o2: laser_b, radius: 0.285, initial: {x: 0.65, phi: 3.14159, z: 0.365}}
  p: {type: frame_to_frame, o1: elbow, o2: tool, initial: {x: 0.3, z: -0.3}}
  c:
    type: custom
    o1: elbow
    o2: tool
    coordinates: [c1, c2, c3, c4, c5, c6]
    chain: [{rz: c1}, {xyz: [0.1, 0, 0]}, {ty: c2}, {rx: c3}, {tz: c4}, {ry: c5}, {rpy: [0.1, 0.2, 0.3]}, {tx: c6}]
    initial: {c4: -0.3}
  d: {type: point_to_point, o1: elbow, o2: tool, initial: {distance: 0.4}}
constraints:
  - {output: a.x, trajectory: 0.6}
  - {output: a.y, trajectory: 0.0}
  - {output: b.x, trajectory: 0.65}
  - {output: b.alpha, trajectory: 0.0}
measurements:
  - {of: a.z, sigma: 0.0005}
  - {of: b.z, sigma: 0.0005}
simulation: {dt: 0.001, duration: 1}
)";
}

}  // namespace itasc::test
