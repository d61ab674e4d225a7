#pragma once
// A small dense Cholesky factorisation in place, for the hot loop (velocity solver, estimator):
// no allocation, no exception, no blocking overhead at the sizes of a task (up to tens).

#include <cmath>

#include <Eigen/Core>

namespace itasc {

/// G = L L^T in place: L in the lower triangle (the upper one is left as it was, unread).
/// Reads only the lower triangle of G. False where G is not (numerically) positive definite
/// or not finite. Any square dense G (a fixed-size one unrolls); written through a const
/// reference, the Eigen idiom that also takes a temporary Map or Ref.
template <typename Derived>
bool choleskyInPlace(const Eigen::MatrixBase<Derived>& G_) {
  Eigen::MatrixBase<Derived>& G = const_cast<Eigen::MatrixBase<Derived>&>(G_);
  const Eigen::Index m = G.rows();
  for (Eigen::Index j = 0; j < m; ++j) {
    double d = G(j, j);
    for (Eigen::Index k = 0; k < j; ++k) d -= G(j, k) * G(j, k);
    if (!(d > 0) || !std::isfinite(d)) return false;
    d = std::sqrt(d);
    G(j, j) = d;
    for (Eigen::Index i = j + 1; i < m; ++i) {
      double s = G(i, j);
      for (Eigen::Index k = 0; k < j; ++k) s -= G(i, k) * G(j, k);
      G(i, j) = s / d;
    }
  }
  return true;
}

}  // namespace itasc
