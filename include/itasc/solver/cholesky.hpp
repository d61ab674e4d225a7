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
/// shifted matrix deciding it); false otherwise (F is then scratch). F and G are m x m. Up to
/// 8 x 8 the two factorisations run in one loop (their chains overlap; each is, to the bit,
/// choleskyInPlace's of G - t I and of G), beyond one after the other.
template <typename DerivedG, typename DerivedF>
bool choleskyAboveShift(const Eigen::MatrixBase<DerivedG>& G, const Eigen::MatrixBase<DerivedF>& F_, double t) {
  Eigen::MatrixBase<DerivedF>& F = const_cast<Eigen::MatrixBase<DerivedF>&>(F_);
  const Eigen::Index m = G.rows();
  constexpr Eigen::Index kFused = 8;
  if (m > kFused) {
    F = G;
    F.diagonal().array() -= t;
    if (!choleskyInPlace(F)) return false;
    F = G;
    return choleskyInPlace(F);
  }
  double S[kFused][kFused];  // the shifted factor (lower triangle)
  for (Eigen::Index j = 0; j < m; ++j) {
    double ds = G(j, j) - t, d = G(j, j);
    for (Eigen::Index k = 0; k < j; ++k) {
      ds -= S[j][k] * S[j][k];
      d -= F(j, k) * F(j, k);
    }
    if (!(ds > 0) || !std::isfinite(ds) || !(d > 0) || !std::isfinite(d)) return false;
    ds = std::sqrt(ds);
    d = std::sqrt(d);
    S[j][j] = ds;
    F(j, j) = d;
    for (Eigen::Index i = j + 1; i < m; ++i) {
      double ss = G(i, j), s = G(i, j);
      for (Eigen::Index k = 0; k < j; ++k) {
        ss -= S[i][k] * S[j][k];
        s -= F(i, k) * F(j, k);
      }
      S[i][j] = ss / ds;
      F(i, j) = s / d;
    }
  }
  return true;
}

/// Y <- L^-1 Y (forward substitution, each column of Y), L lower triangular (m x m) from
/// choleskyInPlace (its upper triangle is not read). A zero diagonal entry (a factor with a
/// dependent row left out as a zero column, velocity_solver_box.cpp) gives that row 0: the
/// minimum-norm solution over the rows kept. choleskyInPlace's factors have none. Row by row
/// across the columns, so that the columns' division chains overlap (each column's arithmetic
/// is the same as alone, to the bit).
template <typename DerivedL, typename DerivedY>
void forwardSubstitute(const Eigen::MatrixBase<DerivedL>& L, Eigen::MatrixBase<DerivedY>& Y) {
  const Eigen::Index m = L.rows(), n = Y.cols();
  for (Eigen::Index i = 0; i < m; ++i) {
    const double d = L(i, i);
    if (d == 0.0) {
      for (Eigen::Index c = 0; c < n; ++c) Y(i, c) = 0.0;
      continue;
    }
    for (Eigen::Index c = 0; c < n; ++c) {
      double s = Y(i, c);
      for (Eigen::Index k = 0; k < i; ++k) s -= L(i, k) * Y(k, c);
      Y(i, c) = s / d;
    }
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

/// y <- (L L^T)^-1 y and z <- (L L^T)^-1 z (forward, then backward substitution, zero pivots as
/// above) for two right-hand sides at once: the two chains overlap, each vector's arithmetic is
/// forwardSubstitute's and backwardSubstitute's to the bit.
template <typename DerivedL, typename DerivedY, typename DerivedZ>
void choleskySolve2(const Eigen::MatrixBase<DerivedL>& L, Eigen::MatrixBase<DerivedY>& y, Eigen::MatrixBase<DerivedZ>& z) {
  const Eigen::Index m = L.rows();
  for (Eigen::Index i = 0; i < m; ++i) {
    const double d = L(i, i);
    if (d == 0.0) {
      y[i] = 0.0, z[i] = 0.0;
      continue;
    }
    double s = y[i], u = z[i];
    for (Eigen::Index k = 0; k < i; ++k) s -= L(i, k) * y[k], u -= L(i, k) * z[k];
    y[i] = s / d, z[i] = u / d;
  }
  for (Eigen::Index i = m - 1; i >= 0; --i) {
    const double d = L(i, i);
    if (d == 0.0) {
      y[i] = 0.0, z[i] = 0.0;
      continue;
    }
    double s = y[i], u = z[i];
    for (Eigen::Index k = i + 1; k < m; ++k) s -= L(k, i) * y[k], u -= L(k, i) * z[k];
    y[i] = s / d, z[i] = u / d;
  }
}

}  // namespace itasc
