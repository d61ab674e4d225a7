// laser_on_cylinder (paper eq. 4-6): o1 on the axis, x along it;
//   f1 = o1 Tx(x) Rx(alpha) Tz(R) (the spot on the surface, z along the outward normal),
//   f2, o2 as for the plane. Task-file key: radius (m, > 0).
#include <cstdio>
#include <stdexcept>

#include "itasc/kinematics/pose.hpp"
#include "itasc/task/ray_cast.hpp"
#include "laser_kind.hpp"

namespace itasc {

namespace {
std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

class LaserOnCylinder final : public detail::LaserKind {
 public:
  const char* name() const override { return "laser_on_cylinder"; }
  std::vector<const char*> keys() const override { return {"radius"}; }
  VirtualKinematicChain read(std::string n, int o1, int o2, const FeatureReader& r) const override {
    return makeLaserOnCylinder(std::move(n), o1, o2, r.positive("radius"));
  }
  std::string describeParameters(const VirtualKinematicChain& f) const override { return ", radius " + number(f.radius); }
  bool sense(const VirtualKinematicChain& f, const Pose& X_W_O1, const Pose& X_W_O2, SensedSpot& s) const override {
    auto cast = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& u) {
      return rayCylinder(p, u, X_W_O1.p, X_W_O1.R.col(0), f.radius);
    };
    if (!castBeam(X_W_O2, cast, s)) return false;
    const Eigen::Vector3d local = X_W_O1.inverse() * s.spot_W;
    s.surface = Eigen::Vector2d(local.x(), std::atan2(-local.y(), local.z()));  // x, alpha: Rx(alpha) (0, 0, R)
    return true;
  }
  double surfaceScale(const VirtualKinematicChain& f, int c) const override {
    return c == 0 ? 1.0 : (c == 1 ? f.radius : 0.0);  // x; alpha, an arc of radius R
  }

  // The beam misses the barrel: y_r = rho, the distance of the beam's line from the axis, to
  // be driven to R sin(kRecoveryIncidence). In o1 (x along the axis) with P = I - e1 e1^T,
  // laser origin p and beam d: the closest approach lies z* = -(Pp . Pd) / |Pd|^2 along the
  // beam, at s = p + z* d, r = P s, rho = |r|. The beam meets the surface iff rho < R, and at
  // rho = R the entering root of laser_closure.hpp is z*: the output continues the closure
  // there, with the spot on the silhouette (x = s_x, alpha of r). By the envelope theorem
  // d rho / dp = r^ and d rho / dd = z* r^ (r^ = r / rho), and ddot = w x d, so
  //   rhodot = r^.v + z* (d x r^).w,   g = [r^; z* (d x r^)].
  // No recovery where the closest approach lies behind the laser (z* <= 0), the laser is
  // inside the barrel, or the beam runs along the axis or through it.
  bool recovery(const VirtualKinematicChain& f, const Pose& X_W_O1, const Pose& X_W_O2, RecoveryOutput& r) const override {
    const Eigen::Matrix3d& R1 = X_W_O1.R;
    const Eigen::Vector3d p = R1.transpose() * (X_W_O2.p - X_W_O1.p), d = R1.transpose() * X_W_O2.R.col(2);
    const Eigen::Vector2d u(p.y(), p.z()), w(d.y(), d.z());
    const double a = w.squaredNorm();
    if (!(a > 1e-12) || !(u.norm() > f.radius)) return false;
    const double zs = -u.dot(w) / a;
    if (!(zs > 0)) return false;
    const Eigen::Vector2d rr = u + zs * w;
    const double rho = rr.norm();
    if (!(rho > 1e-9)) return false;
    const Eigen::Vector3d rhat_W = R1 * Eigen::Vector3d(0.0, rr.x() / rho, rr.y() / rho);
    r.value = rho;
    r.target = f.radius * std::sin(kRecoveryIncidence);
    r.gradient << rhat_W, zs * X_W_O2.R.col(2).cross(rhat_W);
    return true;
  }
  // The target spot (x, alpha): f1 = o1 Tx(x) Rx(alpha) Tz(R), normal (0, -sin alpha, cos alpha).
  bool targetInView(const VirtualKinematicChain& f, const Pose& X_W_O1, const Pose& X_W_O2,
                    const Vector6& target) const override {
    const Eigen::Vector3d p = X_W_O1.R.transpose() * (X_W_O2.p - X_W_O1.p);
    const Eigen::Vector3d n(0.0, -std::sin(target[1]), std::cos(target[1]));
    return seen(p, Eigen::Vector3d(target[0], 0.0, 0.0) + f.radius * n, n);
  }
};
}  // namespace

const FeatureKind& laserOnCylinderKind() {
  static const LaserOnCylinder kind;
  return kind;
}

VirtualKinematicChain makeLaserOnCylinder(std::string name, int o1, int o2, double radius) {
  if (!(radius > 0) || !std::isfinite(radius)) throw std::invalid_argument("cylinder radius must be positive");
  VirtualKinematicChain v;
  v.name = std::move(name);
  v.kind = &laserOnCylinderKind();
  v.o1 = o1;
  v.o2 = o2;
  v.radius = radius;
  v.chain.addMotion(Pose::Identity(), MotionType::Prismatic, Eigen::Vector3d::UnitX(), 0);  // x along the axis
  v.chain.addMotion(Pose::Identity(), MotionType::Revolute, Eigen::Vector3d::UnitX(), 1);   // alpha about the axis
  v.chain.addFixed(Pose::Translation(Eigen::Vector3d(0, 0, radius)));                       // onto the surface
  detail::addLaserSubmotionsIIandIII(v.chain);
  v.coordinate_names = {"x", "alpha", "phi", "theta", "psi", "z"};
  v.submotion = {1, 1, 2, 2, 2, 3};
  v.initial << 0, 0, M_PI, 0, 0, 0.5;
  return v;
}

}  // namespace itasc
