#pragma once
// An independent reference for the bounded, prioritised least squares: the strictly
// prioritised (lexicographic) optimum under box bounds, by enumeration of the active sets.
//
// With X_0 = {x : lo <= x <= hi}, level k keeps X_k = argmin_{x in X_{k-1}} ||A_k x - b_k||^2.
// The image y_k = A_k x over X_k is unique (a strictly convex function of y over a convex
// set), so X_k = {x in box : A_j x = y_j, j <= k}; a last level min ||x||^2 makes x unique.
// Each level is solved by trying every assignment of the variables to {free, at lo, at hi}
// (3^n): the reduced equality-constrained least squares of the free variables, its
// minimum-norm solution kept if it lies in the box; the best feasible objective is the level's
// optimum (some assignment's minimum-norm solution attains it). Exponential: n <= 7 only.
//
// With inequality rows (lexicographicOptimumWithInequalities): level k also has rows
// l_k <= C_k x <= u_k, hard from level k on (they rank above level k's equalities, as in the
// bounded solve): X_k = argmin ||A_k x - b_k||^2 over {x in X_{k-1} : l_k <= C_k x <= u_k}.
// Each carried inequality row is enumerated too ({inactive, at l, at u}: 3^(n + rows)); where
// a level's inequalities cannot be held over X_{k-1}, there is no optimum (ok = false).
#include <cmath>
#include <vector>

#include <Eigen/Dense>

namespace itasc::test {

struct LexicographicResult {
  Eigen::VectorXd x;
  std::vector<Eigen::VectorXd> images;  ///< A_k x per level
  std::vector<double> residual;         ///< ||A_k x - b_k|| per level
  bool ok = false;
};

namespace detail {
// min ||A x - b||^2 s.t. E x = f (E may have no rows), minimum-norm x; false if E x = f has no
// solution. Exact to rounding for the small dense problems of the tests.
inline bool constrainedLeastSquares(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::MatrixXd& E,
                                    const Eigen::VectorXd& f, Eigen::VectorXd& x) {
  const Eigen::Index n = A.cols();
  if (n == 0) {
    x.resize(0);
    return E.rows() == 0 || f.norm() < 1e-9 * (1 + f.norm());
  }
  if (E.rows() == 0) {
    x = A.completeOrthogonalDecomposition().solve(b);
    return true;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  svd.setThreshold(1e-10);
  const Eigen::VectorXd xp = svd.solve(f);
  if ((E * xp - f).norm() > 1e-8 * (1 + f.norm())) return false;
  const Eigen::Index r = svd.rank();
  const Eigen::MatrixXd Z = svd.matrixV().rightCols(n - r);
  if (Z.cols() == 0) {
    x = xp;
    return true;
  }
  const Eigen::MatrixXd AZ = A * Z;
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(AZ);
  cod.setThreshold(1e-10);
  x = xp + Z * cod.solve(b - A * xp);
  return true;
}
}  // namespace detail

/// Inequality rows of one level: l <= C x <= u (C may have no rows; +-inf for no bound).
struct LevelInequalities {
  Eigen::MatrixXd C;
  Eigen::VectorXd l, u;
};

/// The lexicographic optimum of levels (A_k, b_k) under lo <= x <= hi and the inequality rows
/// ineq[k] (one per level, or empty), then (min_norm) min ||x||.
inline LexicographicResult lexicographicOptimumWithInequalities(const std::vector<Eigen::MatrixXd>& A,
                                                                const std::vector<Eigen::VectorXd>& b,
                                                                const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                                                                const std::vector<LevelInequalities>& ineq,
                                                                bool min_norm = true) {
  const int n = static_cast<int>(lo.size());
  Eigen::MatrixXd G(0, n);  // the inequality rows carried so far
  Eigen::VectorXd gl(0), gu(0);
  LexicographicResult out;
  Eigen::MatrixXd E(0, n);
  Eigen::VectorXd f(0);
  std::vector<Eigen::MatrixXd> levels = A;
  std::vector<Eigen::VectorXd> targets = b;
  if (min_norm) {
    levels.push_back(Eigen::MatrixXd::Identity(n, n));  // the last level: min ||x||
    targets.push_back(Eigen::VectorXd::Zero(n));
  }
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const Eigen::MatrixXd& Ak = levels[k];
    if (k < ineq.size() && ineq[k].C.rows() > 0) {  // level k's inequality rows join the carried ones
      const Eigen::Index p = G.rows(), q = ineq[k].C.rows();
      G.conservativeResize(p + q, n);
      G.bottomRows(q) = ineq[k].C;
      gl.conservativeResize(p + q);
      gl.tail(q) = ineq[k].l;
      gu.conservativeResize(p + q);
      gu.tail(q) = ineq[k].u;
    }
    const int pg = static_cast<int>(G.rows());
    long total = 1;
    for (int i = 0; i < n + pg; ++i) total *= 3;
    double best = 1e300;
    Eigen::VectorXd best_x;
    std::vector<int> state(static_cast<std::size_t>(n + pg));
    for (long code = 0; code < total; ++code) {
      long c = code;
      int nf = 0, na = 0;
      bool valid = true;
      for (int i = 0; i < n + pg; ++i) {
        state[static_cast<std::size_t>(i)] = static_cast<int>(c % 3);  // 0 free/inactive, 1 at lo, 2 at hi
        c /= 3;
        if (i < n) nf += state[static_cast<std::size_t>(i)] == 0;
        else if (state[static_cast<std::size_t>(i)] != 0) {
          ++na;
          const double bound = state[static_cast<std::size_t>(i)] == 1 ? gl[i - n] : gu[i - n];
          valid = valid && std::isfinite(bound);
        }
      }
      if (!valid || (n - nf) + na > n) continue;  // more active bounds than joints: not a vertex of interest
      Eigen::VectorXd xs = Eigen::VectorXd::Zero(n);  // fixed part
      Eigen::MatrixXd AF(Ak.rows(), nf), EF(E.rows() + na, nf);
      Eigen::MatrixXd Efull(E.rows() + na, n);
      Eigen::VectorXd ffull(E.rows() + na);
      Efull.topRows(E.rows()) = E;
      ffull.head(E.rows()) = f;
      for (int i = 0, r = static_cast<int>(E.rows()); i < pg; ++i) {
        const int st = state[static_cast<std::size_t>(n + i)];
        if (st == 0) continue;
        Efull.row(r) = G.row(i);
        ffull[r] = st == 1 ? gl[i] : gu[i];
        ++r;
      }
      for (int i = 0, j = 0; i < n; ++i) {
        const int s = state[static_cast<std::size_t>(i)];
        if (s == 0) {
          AF.col(j) = Ak.col(i);
          EF.col(j) = Efull.col(i);
          ++j;
        } else {
          xs[i] = s == 1 ? lo[i] : hi[i];
        }
      }
      Eigen::VectorXd xf;
      if (!detail::constrainedLeastSquares(AF, targets[k] - Ak * xs, EF, ffull - Efull * xs, xf)) continue;
      Eigen::VectorXd x = xs;
      bool inside = true;
      for (int i = 0, j = 0; i < n; ++i)
        if (state[static_cast<std::size_t>(i)] == 0) {
          x[i] = xf[j++];
          inside = inside && x[i] >= lo[i] - 1e-9 && x[i] <= hi[i] + 1e-9;
        }
      for (int i = 0; inside && i < pg; ++i)
        if (state[static_cast<std::size_t>(n + i)] == 0) {
          const double v = G.row(i).dot(x);
          inside = v >= gl[i] - 1e-9 * (1 + std::abs(gl[i])) && v <= gu[i] + 1e-9 * (1 + std::abs(gu[i]));
        }
      if (!inside) continue;
      const double obj = (Ak * x - targets[k]).squaredNorm();
      if (obj < best - 1e-12) {
        best = obj;
        best_x = x;
      }
    }
    if (best_x.size() == 0) return out;  // no feasible point (lo > hi)
    out.x = best_x;
    if (min_norm && k + 1 == levels.size()) break;
    out.images.push_back(Ak * best_x);
    out.residual.push_back(std::sqrt(best));
    E.conservativeResize(E.rows() + Ak.rows(), n);
    E.bottomRows(Ak.rows()) = Ak;
    f.conservativeResize(f.size() + Ak.rows());
    f.tail(Ak.rows()) = Ak * best_x;
  }
  out.ok = true;
  return out;
}

/// The lexicographic optimum of levels (A_k, b_k) under lo <= x <= hi, then (min_norm) min ||x||.
inline LexicographicResult lexicographicOptimum(const std::vector<Eigen::MatrixXd>& A, const std::vector<Eigen::VectorXd>& b,
                                                const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                                                bool min_norm = true) {
  return lexicographicOptimumWithInequalities(A, b, lo, hi, {}, min_norm);
}

}  // namespace itasc::test
