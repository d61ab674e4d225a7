// laser_on_plane (paper eq. 1-3): o1 on the plane, z along the normal towards the laser;
//   f1 = o1 Tx(x) Ty(y) (the spot), f2 = f1 Rx(phi) Ry(theta) Rz(psi), o2 = f2 Tz(-z).
#include "itasc/task/ray_cast.hpp"
#include "laser_kind.hpp"

namespace itasc {

namespace {
class LaserOnPlane final : public detail::LaserKind {
 public:
  const char* name() const override { return "laser_on_plane"; }
  VirtualKinematicChain read(std::string n, int o1, int o2, const FeatureReader&) const override {
    return makeLaserOnPlane(std::move(n), o1, o2);
  }
  bool sense(const VirtualKinematicChain&, const Pose& X_W_O1, const Pose& X_W_O2, SensedSpot& s) const override {
    auto cast = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& u) {
      return rayPlane(p, u, X_W_O1.p, X_W_O1.R.col(2));
    };
    if (!castBeam(X_W_O2, cast, s)) return false;
    s.surface = (X_W_O1.inverse() * s.spot_W).head<2>();  // x, y on the plane
    return true;
  }
  double surfaceScale(const VirtualKinematicChain&, int c) const override { return c < 2 ? 1.0 : 0.0; }

  // The beam d points away from the plane (or along it): y_r = n.d, the cosine of the beam
  // against the outward normal n (z of o1), to be driven to -cos(kRecoveryIncidence). With n
  // turning with o1 and d with o2, d(n.d)/dt = n.((w2 - w1) x d) = (d x n).w: g = [0; d x n].
  // A laser at or behind the plane (its height h = n.(p2 - p1) below kStandoff / 2) cannot see
  // it by turning: y_r = h first, driven to kStandoff in front, with hdot = n.v: g = [n; 0].
  static constexpr double kStandoff = 0.05;  // m
  bool recovery(const VirtualKinematicChain&, const Pose& X_W_O1, const Pose& X_W_O2, RecoveryOutput& r) const override {
    const Eigen::Vector3d n = X_W_O1.R.col(2), d = X_W_O2.R.col(2);
    const double h = n.dot(X_W_O2.p - X_W_O1.p);
    if (!std::isfinite(h)) return false;
    if (h < 0.5 * kStandoff) {
      r.value = h;
      r.target = kStandoff;
      r.gradient << n, Eigen::Vector3d::Zero();
      return true;
    }
    r.value = n.dot(d);
    r.target = -std::cos(kRecoveryIncidence);
    r.gradient << Eigen::Vector3d::Zero(), d.cross(n);
    return true;
  }
  // The target spot (x, y) on the plane, seen from the laser's origin.
  bool targetInView(const VirtualKinematicChain&, const Pose& X_W_O1, const Pose& X_W_O2,
                    const Vector6& target) const override {
    const Eigen::Vector3d p = X_W_O1.R.transpose() * (X_W_O2.p - X_W_O1.p);
    return seen(p, Eigen::Vector3d(target[0], target[1], 0.0), Eigen::Vector3d::UnitZ());
  }
};
}  // namespace

const FeatureKind& laserOnPlaneKind() {
  static const LaserOnPlane kind;
  return kind;
}

VirtualKinematicChain makeLaserOnPlane(std::string name, int o1, int o2) {
  VirtualKinematicChain v;
  v.name = std::move(name);
  v.kind = &laserOnPlaneKind();
  v.o1 = o1;
  v.o2 = o2;
  v.chain.addMotion(Pose::Identity(), MotionType::Prismatic, Eigen::Vector3d::UnitX(), 0);  // x
  v.chain.addMotion(Pose::Identity(), MotionType::Prismatic, Eigen::Vector3d::UnitY(), 1);  // y
  detail::addLaserSubmotionsIIandIII(v.chain);
  v.coordinate_names = {"x", "y", "phi", "theta", "psi", "z"};
  v.submotion = {1, 1, 2, 2, 2, 3};
  v.initial << 0, 0, M_PI, 0, 0, 0.5;
  return v;
}

}  // namespace itasc
