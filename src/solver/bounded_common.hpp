#pragma once
// Shared by the bounded solve's files (velocity_solver_bounds.cpp, SNS,
// velocity_solver_active_set.cpp and velocity_solver_box.cpp): the rounding allowance of a
// bound check, the merge of a level's report into the solve's, a bound's task-scale interval
// and blocking step, and a bound's row in a null space.
#include <algorithm>
#include <cmath>
#include <limits>

#include "itasc/solver/velocity_solver.hpp"

namespace itasc::bounded {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// Rounding allowance of a bound check (x in rad/s after scaling by W_q^1/2).
inline double slack(double bound) { return 1e-10 * std::max(1.0, std::abs(bound)); }

/// The report of the level's accepted solve into the solve's report.
inline void merge(const SolveReport& level, int priority, SolveReport& rep) {
  rep.damped |= level.damped;
  rep.sigma_min = std::min(rep.sigma_min, level.sigma_min);
  rep.sigma_min_bounded |= level.sigma_min_bounded;
  if (level.level_not_achieved) {
    rep.level_not_achieved = true;
    if (rep.worst_level == 0) rep.worst_level = priority;
  }
}

/// The task scales s in [dn, up] that keep a bound's value a + s beta within [lo, hi] (SNS's
/// per-bound interval), and the bound it crosses as s grows (cross). A value on its bound to
/// rounding (one a level above saturated) reads as on it, not beyond: below_hi, above_lo.
struct ScaleInterval {
  double up = kInf, dn = -kInf, cross = 0.0;
  bool below_hi = true, above_lo = true;
};
inline ScaleInterval scaleInterval(double a, double beta, double lo, double hi) {
  ScaleInterval v;
  v.below_hi = a <= hi + slack(hi);
  v.above_lo = a >= lo - slack(lo);
  if (std::abs(beta) <= 1e-12 * std::max(1.0, std::abs(a))) {
    if (!v.below_hi) v.up = -kInf, v.cross = hi;
    else if (!v.above_lo) v.up = -kInf, v.cross = lo;
  } else if (beta > 0) {
    v.up = (hi - a) / beta, v.dn = (lo - a) / beta, v.cross = hi;
    if (v.below_hi) v.up = std::max(v.up, 0.0);
    if (v.above_lo) v.dn = std::min(v.dn, 0.0);
  } else {
    v.up = (lo - a) / beta, v.dn = (hi - a) / beta, v.cross = lo;
    if (v.above_lo) v.up = std::max(v.up, 0.0);
    if (v.below_hi) v.dn = std::min(v.dn, 0.0);
  }
  return v;
}

/// The active set's step from a feasible a towards v: where v is beyond a bound (to rounding),
/// the fraction of the step that reaches it (into step) and the bound (into c); false where v
/// holds the bound.
inline bool blockingStep(double a, double v, double lo, double hi, double& step, double& c) {
  if (v > hi + slack(hi)) c = hi;
  else if (v < lo - slack(lo)) c = lo;
  else return false;
  step = std::clamp((c - a) / (v - a), 0.0, 1.0);
  return true;
}

/// A lower bound, by LP duality, on the level's residual |b^ - A^ x| over the points the active
/// set may reach, x = x_prev + z with z in a subspace (projector P) and x within the box as its
/// bound checks read it, lo - slack(lo) <= x <= hi + slack(hi) (the inequality rows left out: a
/// larger set, a smaller minimum). For any nu and c = P A^^T nu, nu^T A^ z = c^T z on that
/// subspace, so
///   |b^ - A^ x| >= nu^T (b^ - A^ x) / |nu| = (nu^T r0 - c^T z) / |nu|
///              >= (nu^T r0 - sum_j max over x_j in the box of c_j (x_j - x_prev_j)) / |nu|,
/// r0 = b^ - A^ x_prev. Given nu^T r0, |nu| > 0 and c (n); -inf where a term is not finite.
inline double residualLowerBound(double nu_r0, double nu_norm, const Eigen::VectorXd& c, const Eigen::VectorXd& x_prev,
                                 const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, int n) {
  double support = 0.0;  // sum_j max c_j (x_j - x_prev_j)
  for (int j = 0; j < n; ++j) {
    if (c[j] == 0.0) continue;  // (an infinite side times zero is no term)
    support += c[j] > 0.0 ? c[j] * (hi[j] + slack(hi[j]) - x_prev[j]) : c[j] * (lo[j] - slack(lo[j]) - x_prev[j]);
  }
  const double bound = (nu_r0 - support) / nu_norm;
  return std::isfinite(bound) ? bound : -kInf;
}

/// out = N c_id^T, a bound's row carried into the null space N (n x n): N's column id for a
/// joint (id < n, row e_id^T), N C.row(id - n)^T for an inequality row.
template <typename Out>
void nullSpaceColumn(const Eigen::MatrixXd& N, const Eigen::MatrixXd& C, int n, int id, Out& out) {
  if (id < n) out = N.col(id);
  else out.noalias() = N.lazyProduct(C.row(id - n).transpose());
}

}  // namespace itasc::bounded
