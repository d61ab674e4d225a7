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

/// F = the Cholesky factor of G where G - t I is positive definite (every eigenvalue of G then
/// exceeds t: the well-conditioned test of the solver's fast paths, one factorisation of the
/// shifted matrix deciding it); false otherwise (F is then scratch). F and G are m x m.
template <typename DerivedG, typename DerivedF>
bool choleskyAboveShift(const Eigen::MatrixBase<DerivedG>& G, const Eigen::MatrixBase<DerivedF>& F_, double t) {
  Eigen::MatrixBase<DerivedF>& F = const_cast<Eigen::MatrixBase<DerivedF>&>(F_);
  F = G;
  F.diagonal().array() -= t;
  if (!choleskyInPlace(F)) return false;
  F = G;
  return choleskyInPlace(F);
}

/// Y <- L^-1 Y (forward substitution, each column of Y), L lower triangular (m x m) from
/// choleskyInPlace (its upper triangle is not read). A zero diagonal entry (a factor with a
/// dependent row left out as a zero column, velocity_solver_box.cpp) gives that row 0: the
/// minimum-norm solution over the rows kept. choleskyInPlace's factors have none.
template <typename DerivedL, typename DerivedY>
void forwardSubstitute(const Eigen::MatrixBase<DerivedL>& L, Eigen::MatrixBase<DerivedY>& Y) {
  const Eigen::Index m = L.rows();
  for (Eigen::Index c = 0; c < Y.cols(); ++c)
    for (Eigen::Index i = 0; i < m; ++i) {
      if (L(i, i) == 0.0) {
        Y(i, c) = 0.0;
        continue;
      }
      double s = Y(i, c);
      for (Eigen::Index k = 0; k < i; ++k) s -= L(i, k) * Y(k, c);
      Y(i, c) = s / L(i, i);
    }
}

/// y <- L^-T y (backward substitution), L as above (a zero diagonal entry: that entry 0).
template <typename DerivedL, typename DerivedY>
void backwardSubstitute(const Eigen::MatrixBase<DerivedL>& L, Eigen::MatrixBase<DerivedY>& y) {
  const Eigen::Index m = L.rows();
  for (Eigen::Index i = m - 1; i >= 0; --i) {
    if (L(i, i) == 0.0) {
      y[i] = 0.0;
      continue;
    }
    double s = y[i];
    for (Eigen::Index k = i + 1; k < m; ++k) s -= L(k, i) * y[k];
    y[i] = s / L(i, i);
  }
}

}  // namespace itasc
