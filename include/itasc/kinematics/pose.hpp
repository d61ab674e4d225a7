#pragma once
// Rigid transforms and twists: the notation used throughout itasc.
//
// Notation (see docs/notation.md): X_A_B is the pose of frame B in frame A, so that
// p_A = X_A_B * p_B, and products pair up: X_W_F2 = X_W_F1 * X_F1_F2.
// Twists and Jacobian columns are 6-vectors [v; w] (linear part first), expressed in a
// stated frame about a stated reference point. Units: m, rad.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace itasc {

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Matrix6X = Eigen::Matrix<double, 6, Eigen::Dynamic>;

/// A rigid transform X_A_B = (R_A_B, p_A_B), stored as a rotation matrix and a translation.
struct Pose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();

  static Pose Identity() { return Pose{}; }
  static Pose Translation(const Eigen::Vector3d& t) { return Pose{Eigen::Matrix3d::Identity(), t}; }
  static Pose Rotation(const Eigen::Matrix3d& r) { return Pose{r, Eigen::Vector3d::Zero()}; }

  /// X_A_C = X_A_B * X_B_C
  Pose operator*(const Pose& X_B_C) const {
    Pose X_A_C;
    X_A_C.R.noalias() = R * X_B_C.R;
    X_A_C.p.noalias() = R * X_B_C.p;
    X_A_C.p += p;
    return X_A_C;
  }
  /// p_A = X_A_B * p_B
  Eigen::Vector3d operator*(const Eigen::Vector3d& p_B) const { return R * p_B + p; }

  Pose inverse() const {
    Pose X_B_A;
    X_B_A.R = R.transpose();
    X_B_A.p.noalias() = -(X_B_A.R * p);
    return X_B_A;
  }

  Eigen::Isometry3d isometry() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = p;
    return T;
  }
};

/// Roll-pitch-yaw as in URDF: fixed axes X, then Y, then Z, i.e. R = Rz(yaw) Ry(pitch) Rx(roll).
inline Eigen::Matrix3d rotationFromRpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

/// The rotation vector (axis * angle) of R, angle in [0, pi]. Well defined near the identity and
/// accurate to machine precision for small angles; near pi the axis is recovered from the
/// symmetric part.
inline Eigen::Vector3d rotationLog(const Eigen::Matrix3d& R) {
  const Eigen::Vector3d w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));  // 2 sin(th) axis
  const double cos_th = 0.5 * (R.trace() - 1.0);
  const double sin_th = 0.5 * w.norm();
  // Small angles (every converging loop): th / (2 sin th) = asin(s) / (2 s) with s = sin th,
  // = 1/2 (1 + s^2/6 + 3 s^4/40 + O(s^6)): below s = 1e-3 the remainder (5/112 s^6) is under
  // 1e-19, so this is as exact as the atan2 below, without it.
  if (cos_th > 0 && sin_th < 1e-3) {
    const double s2 = sin_th * sin_th;
    return 0.5 * (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0))) * w;
  }
  const double th = std::atan2(sin_th, cos_th);
  if (M_PI - th > 1e-6) return (th / (2.0 * sin_th)) * w;
  // Near pi: R ~ 2 a a^T - I; take the largest diagonal entry for the axis.
  const Eigen::Matrix3d S = 0.5 * (R + Eigen::Matrix3d::Identity());
  int i = 0;
  S.diagonal().maxCoeff(&i);
  Eigen::Vector3d a = S.col(i) / std::sqrt(std::max(S(i, i), 1e-300));
  if (a.dot(w) < 0) a = -a;
  return th * a.normalized();
}

/// Pose error as a twist-like 6-vector [p_target - p; log(R_target R^T)], both expressed in the
/// common frame A of the two poses, reference point the origin of X_A_current. A small motion of
/// `current` by this twist (applied about its own origin) reaches `target` to first order.
inline Vector6 poseError(const Pose& X_A_current, const Pose& X_A_target) {
  Vector6 e;
  e.head<3>() = X_A_target.p - X_A_current.p;
  e.tail<3>() = rotationLog(X_A_target.R * X_A_current.R.transpose());
  return e;
}

/// Skew-symmetric matrix [v]x, so that [v]x w = v x w.
inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

/// R * Rot(e_i, angle) for the coordinate axis e_i (i = 0, 1, 2), given c = cos(angle) and
/// s = sin(angle): the rotation about the frame's own axis i, on two columns (12 multiplications).
inline void rightMultiplyAxisRotation(Eigen::Matrix3d& R, int i, double c, double s) {
  const int j = (i + 1) % 3, k = (i + 2) % 3;
  const Eigen::Vector3d cj = R.col(j), ck = R.col(k);
  R.col(j) = c * cj + s * ck;
  R.col(k) = c * ck - s * cj;
}

/// Rotation about a unit axis by an angle (Rodrigues).
inline Eigen::Matrix3d rotationAbout(const Eigen::Vector3d& unit_axis, double angle) {
  return Eigen::AngleAxisd(angle, unit_axis).toRotationMatrix();
}

}  // namespace itasc
