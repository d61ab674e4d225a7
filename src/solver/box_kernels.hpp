#pragma once
// The box path's small dense kernels (velocity_solver_box.cpp, velocity_solver_box_face.cpp):
// the rows above's partial Cholesky with its dependence thresholds, and closed-form
// eigenvalues and null directions of matrices up to 3 x 3.
#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace itasc::box {


// A pivot^2 of the rows above's Gram matrix: at most kDependent of its own diagonal (about the
// general path's cut, 64 eps ev_max), the row is a combination of those before it on F (a
// level above left rank short, whose direction the general path's projector leaves out); above
// kPivot of the largest diagonal, independent (an eigenvalue far above that cut); in between,
// declined, so that the two paths' rank decisions cannot differ.
constexpr double kPivot = 1e-8, kDependent = 1e-14;

/// The q x q G (lower triangle) factored over its first p columns in place, G = L L^T there,
/// each pivot checked (kDependent, kPivot): a dependent row gets a zero column in L (and is
/// implied by the others). The trailing (q - p) block is left as the Schur complement
/// G_kk - L_kU L_kU^T. False for a pivot between the two thresholds; `rank` the rows kept.
template <typename Derived>
bool partialCholesky(const Eigen::MatrixBase<Derived>& G_, int p, int q, int& rank) {
  Eigen::MatrixBase<Derived>& G = const_cast<Eigen::MatrixBase<Derived>&>(G_);  // choleskyInPlace's idiom
  rank = 0;
  double max_diag = 0.0;
  for (int j = 0; j < p; ++j) max_diag = std::max(max_diag, G(j, j));
  for (int j = 0; j < p; ++j) {
    const double diag = G(j, j);
    double d = diag;
    for (int k = 0; k < j; ++k) d -= G(j, k) * G(j, k);
    if (!std::isfinite(d)) return false;
    if (d <= kDependent * diag) {
      for (int i = j; i < q; ++i) G(i, j) = 0.0;
      continue;
    }
    if (!(d > kPivot * max_diag)) return false;
    ++rank;
    d = std::sqrt(d);
    G(j, j) = d;
    for (int i = j + 1; i < q; ++i) {
      double s = G(i, j);
      for (int k = 0; k < j; ++k) s -= G(i, k) * G(j, k);
      G(i, j) = s / d;
    }
  }
  for (int a = p; a < q; ++a)
    for (int b = p; b <= a; ++b) {
      double s = G(a, b);
      for (int k = 0; k < p; ++k) s -= G(a, k) * G(b, k);
      G(a, b) = s;
    }
  return true;
}

/// The first n entries of v, and the n x n top-left corner of X: fixed-size views where the size
/// is known at compile time (N > 0, then n == N), else dynamic ones (N == 0). The same storage
/// either way: a kernel written on them does the same arithmetic, with its loops unrolled.
template <int N>
auto headView(Eigen::VectorXd& v, int n) {
  if constexpr (N > 0) return v.template head<N>();
  else return v.head(n);
}
template <int N>
auto cornerView(Eigen::MatrixXd& X, int n) {
  if constexpr (N > 0) return X.template topLeftCorner<N, N>();
  else return X.topLeftCorner(n, n);
}

/// The eigenvalues of a symmetric m x m M (m <= 3), ascending, in closed form (accurate to
/// rounding relative to the largest).
template <typename Derived>
void smallEigenvalues(const Eigen::MatrixBase<Derived>& M, int m, Eigen::Ref<Eigen::VectorXd> ev) {
  if (m == 1) {
    ev[0] = M(0, 0);
  } else if (m == 2) {
    const double h = 0.5 * (M(0, 0) + M(1, 1)), g = std::hypot(0.5 * (M(0, 0) - M(1, 1)), M(1, 0));
    ev[1] = h + g;
    ev[0] = ev[1] > 0.0 ? (M(0, 0) * M(1, 1) - M(1, 0) * M(1, 0)) / ev[1] : h - g;
  } else if constexpr (Derived::RowsAtCompileTime == Eigen::Dynamic || Derived::RowsAtCompileTime == 3) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
    es.computeDirect(Eigen::Matrix3d(M), Eigen::EigenvaluesOnly);
    ev = es.eigenvalues();
  }
}

/// A null direction of a 3 x 3 symmetric S of rank 2 (to rounding): the largest cross product
/// of two of its columns (not normalised; zero if S has rank below 2).
inline Eigen::Vector3d nullDirection3(const Eigen::Matrix3d& S) {
  const Eigen::Vector3d c01 = S.col(0).cross(S.col(1)), c02 = S.col(0).cross(S.col(2)), c12 = S.col(1).cross(S.col(2));
  const double n01 = c01.squaredNorm(), n02 = c02.squaredNorm(), n12 = c12.squaredNorm();
  return n01 >= n02 && n01 >= n12 ? c01 : (n02 >= n12 ? c02 : c12);
}

}  // namespace itasc::box
