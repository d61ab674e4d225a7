#include "itasc/kinematics/inverse6.hpp"

#include <cmath>
#include <utility>

namespace itasc {

bool invert6(const Matrix6& A, Matrix6& inv) {
  // On a plain row-major augmented array [A | I], no blocking machinery.
  double a[6][12];
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) {
      a[r][c] = A(r, c);
      a[r][c + 6] = r == c ? 1.0 : 0.0;
    }
  for (int c = 0; c < 6; ++c) {
    int p = c;
    for (int r = c + 1; r < 6; ++r)
      if (std::abs(a[r][c]) > std::abs(a[p][c])) p = r;
    if (!(std::abs(a[p][c]) > 0)) return false;
    if (p != c)
      for (int k = 0; k < 12; ++k) std::swap(a[p][k], a[c][k]);
    const double d = 1.0 / a[c][c];
    for (int k = c; k < 12; ++k) a[c][k] *= d;
    for (int r = 0; r < 6; ++r) {
      if (r == c) continue;
      const double f = a[r][c];
      if (f == 0) continue;
      for (int k = c; k < 12; ++k) a[r][k] -= f * a[c][k];
    }
  }
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) inv(r, c) = a[r][c + 6];
  return true;
}

namespace {
// M^-1 by cofactors (M^-1 = adj(M) / det M, with the rows of adj(M)^T the cross products of
// M's columns), if |det M| >= min_volume |m0| |m1| |m2|.
bool invert3(const Eigen::Matrix3d& M, Eigen::Matrix3d& inv, double min_volume) {
  const Eigen::Vector3d c0 = M.col(1).cross(M.col(2)), c1 = M.col(2).cross(M.col(0)), c2 = M.col(0).cross(M.col(1));
  const double det = M.col(0).dot(c0);
  const double volume = M.col(0).norm() * M.col(1).norm() * M.col(2).norm();
  if (!(std::abs(det) >= min_volume * volume) || !(volume > 0) || !std::isfinite(det)) return false;
  const double s = 1.0 / det;
  inv.row(0) = s * c0.transpose();
  inv.row(1) = s * c1.transpose();
  inv.row(2) = s * c2.transpose();
  return true;
}
}  // namespace

bool invert6ByAngularBlock(const Matrix6& J, const std::array<int, 3>& rot, Matrix6& inv, double min_volume) {
  std::array<int, 3> lin{};  // the other columns: exactly three if rot names three distinct ones
  int n = 0;
  for (int c = 0; c < 6; ++c)
    if (c != rot[0] && c != rot[1] && c != rot[2]) {
      if (n == 3) return false;
      lin[static_cast<std::size_t>(n++)] = c;
    }
  if (n != 3) return false;
  Eigen::Matrix3d P, Q, R, S;
  for (int k = 0; k < 3; ++k) {
    const int l = lin[static_cast<std::size_t>(k)], r = rot[static_cast<std::size_t>(k)];
    P.col(k) = J.col(l).head<3>();
    R.col(k) = J.col(l).tail<3>();
    Q.col(k) = J.col(r).head<3>();
    S.col(k) = J.col(r).tail<3>();
  }
  Eigen::Matrix3d Si, Ci;
  if (!invert3(S, Si, min_volume)) return false;
  Eigen::Matrix3d X;
  X.noalias() = Q * Si;
  Eigen::Matrix3d C = P;
  C.noalias() -= X * R;
  if (!invert3(C, Ci, min_volume)) return false;
  Eigen::Matrix3d CiX, SiRCi;
  CiX.noalias() = Ci * X;
  Eigen::Matrix3d SiR;
  SiR.noalias() = Si * R;
  SiRCi.noalias() = SiR * Ci;
  Eigen::Matrix3d lower_right = Si;
  lower_right.noalias() += SiRCi * X;
  // Scatter the blocks back: row lin[i] / rot[i] of J^-1, columns [v; w] in place.
  for (int i = 0; i < 3; ++i) {
    const int l = lin[static_cast<std::size_t>(i)], r = rot[static_cast<std::size_t>(i)];
    inv.row(l).head<3>() = Ci.row(i);
    inv.row(l).tail<3>() = -CiX.row(i);
    inv.row(r).head<3>() = -SiRCi.row(i);
    inv.row(r).tail<3>() = lower_right.row(i);
  }
  return true;
}

}  // namespace itasc
