#pragma once
// What the two laser kinds share (paper eq. 1-6): submotions II and III (the X-Y-Z Euler
// angles of the beam, the distance z back along it), the closed form (laser_closure.hpp), the
// front-face rule and the distance reading. Private to src/task/features/.

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "itasc/task/feature_kind.hpp"
#include "itasc/task/laser_closure.hpp"

namespace itasc::detail {

// Submotion II (f1 -> f2, Euler X-Y-Z) and III (f2 -> o2: back along the beam) of the lasers.
inline void addLaserSubmotionsIIandIII(PrimitiveChain& c) {
  constexpr MotionType T = MotionType::Prismatic, R = MotionType::Revolute;
  c.addMotion(Pose::Identity(), R, Eigen::Vector3d::UnitX(), 2);   // phi
  c.addMotion(Pose::Identity(), R, Eigen::Vector3d::UnitY(), 3);   // theta
  c.addMotion(Pose::Identity(), R, Eigen::Vector3d::UnitZ(), 4);   // psi
  c.addMotion(Pose::Identity(), T, -Eigen::Vector3d::UnitZ(), 5);  // z: o2 = f2 Tz(-z)
}

class LaserKind : public FeatureKind {
 public:
  static constexpr int kDistance = 5;  // coordinate z: the distance along the beam
  std::array<int, 3> angularBlock(const VirtualKinematicChain&) const override { return {2, 3, 4}; }
  bool hasClosedForm() const override { return true; }
  bool closeLoop(const VirtualKinematicChain& f, double tolerance, LoopData& d) const override {
    return closeLaserLoop(f, tolerance, d);
  }
  bool jacobians(const VirtualKinematicChain& f, LoopData& d) const override { return laserJacobians(f, d); }
  int inverseRow(const VirtualKinematicChain& f, const LoopData& d, std::uint8_t rows, int& index,
                 Vector6& row) const override {
    if (rows != (1u << kDistance)) return -1;  // H of the distance alone: its row in closed form
    index = kDistance;
    return laserDistanceRow(f, d, row) ? 1 : 0;
  }
  std::uint8_t angleCoordinates(const VirtualKinematicChain& f) const override { return laserAngleCoordinates(f); }
  // A physical reading needs the spot in front of the laser (z > 0) and the beam entering the
  // surface: the beam (z of f2) against the outward normal (z of f1), cos(phi) cos(theta) < 0
  // for the X-Y-Z sequence of submotion II.
  bool seesFrontFace(const VirtualKinematicChain&, const Vector6& c) const override {
    return c[kDistance] > 0 && std::cos(c[2]) * std::cos(c[3]) < 0;
  }
  bool spotBehindSensor(const VirtualKinematicChain&, const Vector6& c) const override { return !(c[kDistance] > 0); }
  std::string physicalProblem(const VirtualKinematicChain& f, const Vector6& c) const override {
    if (!spotBehindSensor(f, c)) return "";
    return "the laser's spot lies behind the laser (z = " + std::to_string(c[kDistance]) + " m)";
  }
  int sensedCoordinate() const override { return kDistance; }

  // Derived output `incidence` (rad, in [0, pi]): the angle between the reversed beam -d and the
  // surface's outward normal n at the spot, 0 at normal incidence, pi/2 grazing. With d = z of
  // f2 = Rx(phi) Ry(theta) e_z in f1 (z of f1 = n, submotion II), cos i = -n.d = -cos(phi) cos(theta)
  // (psi turns about the beam and leaves it unchanged). With u = cos i,
  //   di/dphi = -sin(phi) cos(theta) / sin i,   di/dtheta = -cos(phi) sin(theta) / sin i;
  // the gradient has norm 1 near i = 0 but no limit there (normal incidence is the apex of a
  // cone): at sin i below 1e-12 it is set to 0. So bound it from above ("below 30 degrees") or
  // track an angle away from 0; a target of exactly 0 has no well-defined row.
  std::vector<const char*> derivedOutputs() const override { return {"incidence"}; }
  std::uint8_t derivedInputs(int) const override { return (1u << 2) | (1u << 3); }
  void derivedOutput(const VirtualKinematicChain&, int, const Vector6& c, double& value, Vector6& g) const override {
    const double cp = std::cos(c[2]), sp = std::sin(c[2]), ct = std::cos(c[3]), st = std::sin(c[3]);
    const double u = std::clamp(-cp * ct, -1.0, 1.0);
    value = std::acos(u);
    const double sin_i = std::sqrt(std::max(0.0, 1.0 - u * u));
    g.setZero();
    if (sin_i > 1e-12) {
      g[2] = -sp * ct / sin_i;
      g[3] = -cp * st / sin_i;
    }
  }

  // Re-acquisition (FeatureKind::recovery, targetInView): a lost beam is steered back until it
  // meets the surface at kRecoveryIncidence from the normal; a lost feature re-enters once its
  // target spot is seen at kViewIncidence at most. The loop breaks at 90 degrees (the grazing
  // beam), so [60, 80] degrees is the hysteresis band in the geometry itself.
  static constexpr double kRecoveryIncidence = 60.0 * M_PI / 180.0;
  static constexpr double kViewIncidence = 80.0 * M_PI / 180.0;
  /// Whether the laser at p sees the spot s with outward normal n (all in o1) within kViewIncidence.
  static bool seen(const Eigen::Vector3d& p, const Eigen::Vector3d& s, const Eigen::Vector3d& n) {
    const Eigen::Vector3d to_laser = p - s;
    const double len = to_laser.norm();
    return len > 0 && n.dot(to_laser) >= std::cos(kViewIncidence) * len;
  }

 protected:
  /// The reading along the beam of o2 (its z axis from its origin), given the ray cast's
  /// distance `cast(p, u)` on the true surface; the spot's surface coordinates are the kind's.
  template <typename Cast>
  static bool castBeam(const Pose& X_W_O2, Cast cast, SensedSpot& s) {
    const Eigen::Vector3d p = X_W_O2.p, u = X_W_O2.R.col(2);
    const std::optional<double> hit = cast(p, u);
    if (!hit) return false;
    s.distance = *hit;
    s.spot_W = p + *hit * u;
    return true;
  }
};

}  // namespace itasc::detail
