#pragma once
// Shared by the bounded solve's two files (velocity_solver_bounds.cpp, SNS, and
// velocity_solver_active_set.cpp): the rounding allowance of a bound check, the merge of a
// level's report into the solve's, and a bound's row in a null space.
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

/// out = N c_id^T, a bound's row carried into the null space N (n x n): N's column id for a
/// joint (id < n, row e_id^T), N C.row(id - n)^T for an inequality row.
template <typename Out>
void nullSpaceColumn(const Eigen::MatrixXd& N, const Eigen::MatrixXd& C, int n, int id, Out& out) {
  if (id < n) out = N.col(id);
  else out.noalias() = N.lazyProduct(C.row(id - n).transpose());
}

}  // namespace itasc::bounded
