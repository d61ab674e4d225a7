#include "itasc/solver/velocity_solver.hpp"

#include "itasc/solver/cholesky.hpp"

#include "itasc/solver/symmetric_eigen.hpp"

#include <algorithm>
#include <initializer_list>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace itasc {

namespace {
// Y <- L^-1 Y (forward substitution, each column of Y), L lower triangular from choleskyInPlace.
template <typename Derived>
void forwardSubstitute(const Eigen::MatrixXd& L, Eigen::MatrixBase<Derived>& Y) {
  const Eigen::Index m = L.rows();
  for (Eigen::Index c = 0; c < Y.cols(); ++c)
    for (Eigen::Index i = 0; i < m; ++i) {
      double s = Y(i, c);
      for (Eigen::Index k = 0; k < i; ++k) s -= L(i, k) * Y(k, c);
      Y(i, c) = s / L(i, i);
    }
}

// y <- L^-T y (backward substitution).
void backwardSubstitute(const Eigen::MatrixXd& L, Eigen::VectorXd& y) {
  const Eigen::Index m = L.rows();
  for (Eigen::Index i = m - 1; i >= 0; --i) {
    double s = y[i];
    for (Eigen::Index k = i + 1; k < m; ++k) s -= L(k, i) * y[k];
    y[i] = s / L(i, i);
  }
}
}  // namespace

const char* toString(SolverStatus s) {
  switch (s) {
    case SolverStatus::Ok: return "ok";
    case SolverStatus::Degraded: return "degraded";
    case SolverStatus::Failed: return "failed";
  }
  return "?";
}

VelocitySolver::VelocitySolver(const std::vector<int>& priority, const std::vector<double>& weight,
                               const Eigen::VectorXd& joint_weights, const Eigen::VectorXd& velocity_limits,
                               const SolverOptions& options)
    : opt_(options), n_(static_cast<int>(joint_weights.size())) {
  if (priority.size() != weight.size()) throw std::invalid_argument("VelocitySolver: one weight per row");
  if (velocity_limits.size() != n_) throw std::invalid_argument("VelocitySolver: one velocity limit per joint");
  std::map<int, std::vector<int>> by_priority;
  for (std::size_t i = 0; i < priority.size(); ++i) by_priority[priority[i]].push_back(static_cast<int>(i));
  for (const auto& [p, rows] : by_priority) {
    Level L;
    L.priority = p;
    L.rows = rows;
    const int m = static_cast<int>(rows.size());
    L.sqrt_weight.resize(m);
    for (int i = 0; i < m; ++i) L.sqrt_weight[i] = std::sqrt(weight[static_cast<std::size_t>(rows[static_cast<std::size_t>(i)])]);
    L.Ahat.resize(m, n_);
    L.Atil.resize(m, n_);
    L.G.resize(m, m);
    L.UtA.resize(m, n_);
    L.tmp.resize(n_, n_);
    L.bhat.resize(m);
    L.r.resize(m);
    L.coef.resize(m);
    L.Utr.resize(m);
    L.ev.resize(m);
    L.U.resize(m, m);
    L.work.resize(m, m);
    L.C.resize(m, m);
    levels_.push_back(std::move(L));
  }
  inv_sqrt_wq_ = joint_weights.cwiseSqrt().cwiseInverse();
  vmax_ = velocity_limits * options.velocity_limit_factor;
  x_.resize(n_);
  dx_.resize(n_);
  N_.setIdentity(n_, n_);  // stays so with one level
}

bool VelocitySolver::solveWellConditioned(Level& L, double eps, double tol2) {
  // The fast path (MATH.md "Control"): if G - t^2 I is positive definite, with t^2 above both
  // the damping threshold eps^2 and the rank tolerance (absolute, and relative to rounding in
  // G: trace(G) >= lambda_max bounds the Jacobi path's zero2 from above), then every
  // eigenvalue of G exceeds t^2: no damping (lambda = 0) and full rank, so the Jacobi path
  // would compute x += A~^T G^-1 r and N -= A~^T G^-1 A~ exactly; here by Cholesky, G = L L^T.
  const double t2 = std::max({eps * eps, tol2, 64.0 * std::numeric_limits<double>::epsilon() * L.G.trace()});
  L.C = L.G;
  L.C.diagonal().array() -= t2;
  if (!choleskyInPlace(L.C)) return false;
  L.C = L.G;
  if (!choleskyInPlace(L.C)) return false;
  // x += A~^T G^-1 r, G^-1 r = L^-T L^-1 r
  L.coef = L.r;
  forwardSubstitute(L.C, L.coef);
  backwardSubstitute(L.C, L.coef);
  dx_.noalias() = L.Atil.transpose().lazyProduct(L.coef);
  x_ += dx_;
  // The level's residual after its own solution (lower levels cannot change it).
  L.r = L.bhat;
  L.r.noalias() -= L.Ahat.lazyProduct(x_);
  // N -= A~^+ A~ = (L^-1 A~)^T (L^-1 A~): only if a lower level follows.
  if (&L != &levels_.back()) {
    L.UtA = L.Atil;
    forwardSubstitute(L.C, L.UtA);
    L.tmp.noalias() = L.UtA.transpose().lazyProduct(L.UtA);
    N_ -= L.tmp;
  }
  return true;
}

SolveReport VelocitySolver::solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, Eigen::VectorXd& qdot) {
  SolveReport rep;
  rep.sigma_min = 1e300;
  if (!A.allFinite() || !b.allFinite()) {
    qdot.setZero();
    rep.status = SolverStatus::Failed;
    return rep;
  }
  x_.setZero();
  if (levels_.size() > 1) N_.setIdentity();  // read by the levels after the first only
  int dof = n_;  // dimension of the remaining null space
  const double eps = opt_.damping_threshold, lmax2 = opt_.max_damping * opt_.max_damping;
  const double tol2 = opt_.rank_tolerance * opt_.rank_tolerance;

  // Products are coefficient-based (lazyProduct): at these sizes (m <= ~10, n <= ~10) Eigen's
  // blocked GEMM/GEMV kernels cost more in set-up than the arithmetic.
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    Level& L = levels_[k];
    const int m = static_cast<int>(L.rows.size());
    for (int i = 0; i < m; ++i) {
      const int row = L.rows[static_cast<std::size_t>(i)];
      L.Ahat.row(i) = L.sqrt_weight[i] * A.row(row).cwiseProduct(inv_sqrt_wq_.transpose());
      L.bhat[i] = L.sqrt_weight[i] * b[row];
    }
    const bool first = k == 0;
    if (first)
      L.Atil = L.Ahat;
    else
      L.Atil.noalias() = L.Ahat.lazyProduct(N_);
    L.r = L.bhat;
    if (!first) L.r.noalias() -= L.Ahat.lazyProduct(x_);  // x = 0 before the first level
    L.G.noalias() = L.Atil.lazyProduct(L.Atil.transpose());
    if (opt_.cholesky_fast_path && m > 0 && m <= dof && solveWellConditioned(L, eps, tol2)) {
      // sigma_min is known only to exceed the threshold: report the threshold (a bound).
      rep.sigma_min = std::min(rep.sigma_min, eps);
      rep.sigma_min_bounded = true;
      if (L.r.cwiseAbs().maxCoeff() > opt_.residual_tolerance) {
        rep.level_not_achieved = true;
        if (rep.worst_level == 0) rep.worst_level = L.priority;
      }
      if (k + 1 < levels_.size()) dof -= m;
      continue;
    }
    // Eigenvalues ascending; G is overwritten. Warm started from the last cycle's eigenvectors
    // (A changes little from one control cycle to the next): same accuracy, fewer sweeps.
    if (L.warm)
      (void)symmetricEigenWarm(L.G, L.ev, L.U, L.work);
    else
      (void)symmetricEigen(L.G, L.ev, L.U);
    L.warm = L.ev.allFinite();
    const auto& ev = L.ev;
    const auto& U = L.U;

    // sigma_min among the min(m, dof) largest singular values; the others are structural zeros.
    const int meaningful = std::min(m, dof);
    double sigma_min = 0.0;
    if (meaningful > 0) sigma_min = std::sqrt(std::max(ev[m - meaningful], 0.0));
    double lambda2 = 0.0;
    if (meaningful > 0 && sigma_min < eps) {
      const double ratio = sigma_min / eps;
      lambda2 = lmax2 * (1.0 - ratio * ratio);
      if (lambda2 > 0) rep.damped = true;
    }
    if (meaningful > 0) rep.sigma_min = std::min(rep.sigma_min, sigma_min);

    // x += A~^T U diag(1 / (s_i^2 + lambda^2)) U^T r over the non-zero singular values: at most
    // the `meaningful` largest, and above the rank tolerance (absolute, and relative to the
    // rounding noise of the eigenvalues of G, about eps * |G|).
    const double zero2 = std::max(tol2, 64.0 * std::numeric_limits<double>::epsilon() * std::max(ev[m - 1], 0.0));
    L.Utr.noalias() = U.transpose().lazyProduct(L.r);
    int rank = 0;
    for (int i = 0; i < m; ++i) {
      const double s2 = (i >= m - meaningful && ev[i] > zero2) ? ev[i] : 0.0;
      if (s2 > 0) ++rank;
      const double d = s2 + lambda2;
      L.coef[i] = (s2 > 0 && d > 0) ? L.Utr[i] / d : 0.0;
    }
    L.UtA.noalias() = U.transpose().lazyProduct(L.Atil);  // rows: u_i^T A~
    dx_.noalias() = L.UtA.transpose().lazyProduct(L.coef);
    x_ += dx_;

    // The level's residual after its own solution (lower levels cannot change it).
    L.r = L.bhat;
    L.r.noalias() -= L.Ahat.lazyProduct(x_);
    if (L.r.cwiseAbs().maxCoeff() > opt_.residual_tolerance) {
      rep.level_not_achieved = true;
      if (rep.worst_level == 0) rep.worst_level = L.priority;
    }

    // N -= A~^+ A~ = sum over rank directions of (u_i^T A~)^T (u_i^T A~) / s_i^2
    if (k + 1 < levels_.size()) {
      for (int i = 0; i < m; ++i) {
        const double s2 = (i >= m - meaningful && ev[i] > zero2) ? ev[i] : 0.0;
        if (s2 > 0) L.UtA.row(i) /= std::sqrt(s2);
        else L.UtA.row(i).setZero();
      }
      L.tmp.noalias() = L.UtA.transpose().lazyProduct(L.UtA);
      N_ -= L.tmp;
      dof -= rank;
    }
  }

  qdot = inv_sqrt_wq_.cwiseProduct(x_);
  double s = 1.0;
  for (int i = 0; i < n_; ++i) {
    const double a = std::abs(qdot[i]);
    if (a > vmax_[i]) s = std::min(s, vmax_[i] / a);
  }
  if (s < 1.0) {
    qdot *= s;
    rep.scaled = true;
    rep.scale = s;
  }
  if (!qdot.allFinite()) {
    qdot.setZero();
    rep.status = SolverStatus::Failed;
    return rep;
  }
  if (rep.sigma_min == 1e300) rep.sigma_min = 0.0;
  rep.status = (rep.damped || rep.scaled || rep.level_not_achieved) ? SolverStatus::Degraded : SolverStatus::Ok;
  return rep;
}

}  // namespace itasc
