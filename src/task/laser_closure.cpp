#include "itasc/task/laser_closure.hpp"

#include "itasc/task/feature_kind.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace itasc {

namespace {

constexpr double kTwoPi = 2.0 * M_PI;

/// a moved by whole turns to lie within pi of ref.
double nearestTurn(double a, double ref) { return a + kTwoPi * std::nearbyint((ref - a) / kTwoPi); }

}  // namespace

double laserDistance(const VirtualKinematicChain& f, const LoopData& d) {
  // closeLaserLoop's submotions I and III, for z only (the same expressions, the same tests).
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const Pose& X1 = d.X_W_O1;
  const Pose& X2 = d.X_W_O2;
  const Eigen::Vector3d dir = X1.R.transpose() * X2.R.col(2);  // the beam in o1
  Eigen::Vector3d p;
  p.noalias() = X1.R.transpose() * (X2.p - X1.p);
  if (!p.allFinite() || !dir.allFinite()) return kNaN;
  if (f.kind != &laserOnCylinderKind()) {
    if (!(dir.z() < 0 && p.z() > 0)) return kNaN;
    return -p.z() / dir.z();
  }
  const double R = f.radius;
  const double a = dir.y() * dir.y() + dir.z() * dir.z();
  const double b = p.y() * dir.y() + p.z() * dir.z();
  const double c = p.y() * p.y() + p.z() * p.z() - R * R;
  const double disc = b * b - a * c;
  if (!(a > 1e-12 && disc > 0)) return kNaN;
  const double root = std::sqrt(disc);
  const double z = b <= 0 ? c / (root - b) : -(b + root) / a;
  return z > 0 ? z : kNaN;
}

bool closeLaserLoop(const VirtualKinematicChain& f, double tolerance, LoopData& d) {
  if (!d.chif.allFinite()) return false;  // no branch to choose from: the iterations report it
  const Pose& X1 = d.X_W_O1;  // the surface
  const Pose& X2 = d.X_W_O2;  // the laser, robot side
  Eigen::Matrix3d M;          // R_o1_o2, then R_f1_o2
  M.noalias() = X1.R.transpose() * X2.R;
  Eigen::Vector3d p;  // the laser's origin in o1
  p.noalias() = X1.R.transpose() * (X2.p - X1.p);
  const Eigen::Vector3d dir = M.col(2);  // the beam in o1
  const bool cylinder = f.kind == &laserOnCylinderKind();

  // Submotions I and III: where the beam meets the surface.
  double z = 0, x = 0, second = 0;  // second: y on the plane, alpha on the cylinder
  double c_alpha = 1, s_alpha = 0;
  if (!cylinder) {
    if (!(dir.z() < 0 && p.z() > 0)) return false;  // the beam leaves the plane, or is behind it
    z = -p.z() / dir.z();
    x = p.x() + z * dir.x();
    second = p.y() + z * dir.y();
  } else {
    const double R = f.radius;
    const double a = dir.y() * dir.y() + dir.z() * dir.z();
    const double b = p.y() * dir.y() + p.z() * dir.z();
    const double c = p.y() * p.y() + p.z() * p.z() - R * R;
    const double disc = b * b - a * c;
    if (!(a > 1e-12 && disc > 0)) return false;  // along the axis, beside or tangent to the barrel
    const double root = std::sqrt(disc);
    z = b <= 0 ? c / (root - b) : -(b + root) / a;
    if (!(z > 0)) return false;  // inside the barrel, or the barrel is behind the laser
    const double sy = p.y() + z * dir.y(), sz = p.z() + z * dir.z();
    const double r = std::sqrt(sy * sy + sz * sz);  // R to rounding
    c_alpha = sz / r;
    s_alpha = -sy / r;
    x = p.x() + z * dir.x();
    second = d.chif[1];  // alpha: below, with the Euler angles
    // M = Rx(alpha)^T R_o1_o2: rows 1 and 2 turn.
    const Eigen::RowVector3d m1 = M.row(1), m2 = M.row(2);
    M.row(1) = c_alpha * m1 + s_alpha * m2;
    M.row(2) = c_alpha * m2 - s_alpha * m1;
  }

  // Submotion II: the X-Y-Z Euler angles of M. Their cosines and sines on the branch of the
  // previous theta, and (unless the angles are left as they were) the angles themselves.
  const double c_abs = std::sqrt(M(1, 2) * M(1, 2) + M(2, 2) * M(2, 2));
  if (!(c_abs > 1e-6)) return false;  // gimbal lock: the beam grazes the surface
  double sign = std::abs(nearestTurn(d.chif[3], 0.0)) <= 0.5 * M_PI ? 1.0 : -1.0;
  double k = sign / c_abs;
  // cos, sin of alpha (1 on the plane), phi, theta, psi
  std::array<double, 8> cs = {c_alpha, s_alpha, k * M(2, 2), -k * M(1, 2), sign * c_abs, M(0, 2), k * M(0, 0), -k * M(0, 1)};
  double phi = d.chif[2], theta = d.chif[3], psi = d.chif[4];
  int steps = d.angle_steps;
  if (d.closed_form_angles) {
    // Each angle moved by the arcsine of the sine of its change since the last closure, while
    // every change is below 1e-3 rad: asin(x) = x (1 + x^2/6 + 3 x^4/40) to 5e-23 rad, the
    // branch and turns those of the last angles, no atan2. Every 1000 closures, and on a larger
    // change, the angles are computed afresh (atan2) and the branch and turns chosen nearest.
    const std::size_t first = cylinder ? 0 : 1;  // alpha is an angle on the cylinder only (laserAngleCoordinates)
    // (Only from the angles that closure wrote: chi_f set from outside starts afresh.)
    bool small = d.angle_steps >= 0 && d.angle_steps < 1000;
    for (std::size_t j = first; small && j < 4; ++j) small = d.angle_ref[j] == d.chif[static_cast<Eigen::Index>(j) + 1];
    std::array<double, 4> delta{};
    for (std::size_t j = first; small && j < 4; ++j) {
      const double c = cs[2 * j], sn = cs[2 * j + 1], cp = d.angle_cs[2 * j], sp = d.angle_cs[2 * j + 1];
      const double sd = sn * cp - c * sp, cd = c * cp + sn * sp;
      small = cd > 0 && std::abs(sd) < 1e-3;
      delta[j] = sd * (1.0 + sd * sd * (1.0 / 6.0 + sd * sd * (3.0 / 40.0)));
    }
    if (small) {
      if (cylinder) second += delta[0];
      phi += delta[1];
      theta += delta[2];
      psi += delta[3];
    } else {
      if (cylinder) second = nearestTurn(std::atan2(s_alpha, c_alpha), d.chif[1]);
      const double phi0 = std::atan2(-M(1, 2), M(2, 2)), theta0 = std::atan2(M(0, 2), c_abs),
                   psi0 = std::atan2(-M(0, 1), M(0, 0));
      double best = std::numeric_limits<double>::infinity();
      for (const double branch : {1.0, -1.0}) {  // the branch nearest the previous chi_f
        const double a = nearestTurn(branch > 0 ? phi0 : phi0 + M_PI, d.chif[2]);
        const double b = nearestTurn(branch > 0 ? theta0 : M_PI - theta0, d.chif[3]);
        const double c = nearestTurn(branch > 0 ? psi0 : psi0 + M_PI, d.chif[4]);
        const double dist = std::max({std::abs(a - d.chif[2]), std::abs(b - d.chif[3]), std::abs(c - d.chif[4])});
        if (dist < best) {
          best = dist;
          sign = branch;
          phi = a;
          theta = b;
          psi = c;
        }
      }
      k = sign / c_abs;
      cs = {c_alpha, s_alpha, k * M(2, 2), -k * M(1, 2), sign * c_abs, M(0, 2), k * M(0, 0), -k * M(0, 1)};
    }
    steps = small ? d.angle_steps + 1 : 0;
  }
  const double c_phi = cs[2], s_phi = cs[3], c_theta = cs[4], s_theta = cs[5], c_psi = cs[6], s_psi = cs[7];

  // The VKC's frames, composed as forwardKinematics does (virtual_kinematic_chain.cpp):
  //   plane     Tx(x) Ty(y)               Rx(phi) Ry(theta) Rz(psi) Tz(-z)
  //   cylinder  Tx(x) Rx(alpha) [Tz(R)]   Rx(phi) Ry(theta) Rz(psi) Tz(-z)
  std::vector<Pose>& F = d.vkc.X_W_frame;
  Pose X = X1;
  std::size_t i = 0;
  X.p += x * X.R.col(0);
  F[i++] = X;
  if (!cylinder) {
    X.p += second * X.R.col(1);
    F[i++] = X;
  } else {
    rightMultiplyAxisRotation(X.R, 0, c_alpha, s_alpha);
    F[i++] = X;
    X.p += f.radius * X.R.col(2);
    F[i++] = X;
  }
  rightMultiplyAxisRotation(X.R, 0, c_phi, s_phi);
  F[i++] = X;
  rightMultiplyAxisRotation(X.R, 1, c_theta, s_theta);
  F[i++] = X;
  rightMultiplyAxisRotation(X.R, 2, c_psi, s_psi);
  F[i++] = X;
  X.p -= z * X.R.col(2);
  F[i++] = X;

  const double residual = poseError(X, X2).cwiseAbs().maxCoeff();
  if (!(residual <= tolerance)) return false;  // the frames hold a chi_f not taken: the caller re-evaluates
  d.X_W_O2_vkc = X;
  d.chif << x, second, phi, theta, psi, z;
  if (d.closed_form_angles) {  // what the next closure's changes refer to
    d.angle_cs = cs;
    d.angle_ref = {second, phi, theta, psi};
    d.angle_steps = steps;
  }
  d.residual = residual;
  return true;
}

std::uint8_t laserAngleCoordinates(const VirtualKinematicChain& f) {
  return f.kind == &laserOnCylinderKind() ? 0x1E : 0x1C;  // alpha (1); phi, theta, psi (2 to 4)
}

bool laserDistanceRow(const VirtualKinematicChain& f, const LoopData& d, Vector6& row) {
  const std::vector<Pose>& F = d.vkc.X_W_frame;
  const std::size_t i_f1 = f.kind == &laserOnCylinderKind() ? 2 : 1;  // f1: the spot, z along the normal
  const Eigen::Vector3d n = F[i_f1].R.col(2), dir = F[i_f1 + 4].R.col(2);
  const double nd = n.dot(dir);
  if (!(std::abs(nd) > 1e-12)) return false;
  row << n, d.chif[5] * dir.cross(n);
  row /= -nd;
  return true;
}

bool laserJacobians(const VirtualKinematicChain& f, LoopData& d) {
  const std::vector<Pose>& F = d.vkc.X_W_frame;
  const bool cylinder = f.kind == &laserOnCylinderKind();
  const std::size_t i_f1 = cylinder ? 2 : 1;  // the frame f1: the spot, z along the normal
  const Pose& f1 = F[i_f1];
  const Pose& o2 = F[i_f1 + 4];
  const Eigen::Vector3d e1 = F[0].R.col(0), dir = o2.R.col(2);
  const Eigen::Vector3d a1 = F[i_f1 + 1].R.col(0), a2 = F[i_f1 + 2].R.col(1), a3 = F[i_f1 + 3].R.col(2);
  const Eigen::Vector3d r = o2.p - f1.p;  // p - s = -z d
  const double z = d.chif[5];
  const Eigen::Vector3d a23 = a2.cross(a3);
  const double D = a1.dot(a23);
  if (!(std::abs(D) > 1e-12)) return false;  // |n.d| is checked by laserDistanceRow

  // J_vkc: [a x (p - o); a] for a rotation about a through o, [a; 0] for a translation along a.
  Matrix6& J = d.J_vkc;
  J.setZero();
  J.col(0).head<3>() = e1;
  if (cylinder) {
    J.col(1).head<3>() = e1.cross(o2.p - F[1].p);
    J.col(1).tail<3>() = e1;
  } else {
    J.col(1).head<3>() = F[0].R.col(1);
  }
  J.col(2) << a1.cross(r), a1;
  J.col(3) << a2.cross(r), a2;
  J.col(4) << a3.cross(r), a3;
  J.col(5).head<3>() = -dir;

  // J_vkc^-1, row by row.
  Matrix6& Ji = d.Jinv;
  Vector6 rz;
  if (!laserDistanceRow(f, d, rz)) return false;
  const auto spotRow = [&](const Eigen::Vector3d& u) {
    Vector6 row;
    row << u, z * dir.cross(u);
    return Vector6(row + u.dot(dir) * rz);
  };
  Ji.row(0) = spotRow(e1).transpose();
  Vector6 r_alpha = Vector6::Zero();
  if (cylinder) {
    r_alpha = spotRow(f1.R.col(1)) / -f.radius;
    Ji.row(1) = r_alpha.transpose();
  } else {
    Ji.row(1) = spotRow(F[0].R.col(1)).transpose();
  }
  const Eigen::Vector3d b1 = a23 / D, b2 = a3.cross(a1) / D, b3 = a1.cross(a2) / D;
  Ji.row(2) << 0, 0, 0, b1.transpose();
  Ji.row(3) << 0, 0, 0, b2.transpose();
  Ji.row(4) << 0, 0, 0, b3.transpose();
  if (cylinder) {  // w - alphadot e1: b_i.e1 = b_i.a1 = (1, 0, 0)
    Ji.row(2) -= r_alpha.transpose();
  }
  Ji.row(5) = rz.transpose();
  return true;
}

}  // namespace itasc
