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
// The first m rows (entries, leading m x m block) of a workspace; kFull: all of it, as the
// plain matrix (every row of the level active, the common case: no block bookkeeping).
template <bool kFull, typename M>
decltype(auto) topRows(M& X, Eigen::Index m) {
  if constexpr (kFull) return (X);
  else return X.topRows(m);
}
template <bool kFull, typename M>
decltype(auto) head(M& X, Eigen::Index m) {
  if constexpr (kFull) return (X);
  else return X.head(m);
}
template <bool kFull, typename M>
decltype(auto) corner(M& X, Eigen::Index m) {
  if constexpr (kFull) return (X);
  else return X.topLeftCorner(m, m);
}
}  // namespace

void VelocitySolver::sizeLevel(Level& L, int m, int n) {
  L.Ahat.resize(m, n);
  L.Atil.resize(m, n);
  L.tmp.resize(n, n);
  L.bhat.resize(m);
  L.bhat0.resize(m);
  L.r.resize(m);
  // The decomposition's size: the rows' m x m, or the joints' n x n for a level that can
  // hold more rows than joints (the normal form).
  const int d = std::min(m, n);
  L.G.resize(d, d);
  L.U.resize(d, d);
  L.work.resize(d, d);
  L.C.resize(m, m);
  L.UtA.resize(d, n);
  L.coef.resize(std::max(m, n));
  L.coef_b.resize(std::max(m, n));
  L.Utr.resize(d);
  L.ev.resize(d);
}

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
                               const SolverOptions& options, const std::vector<std::uint8_t>& inequality)
    : opt_(options), n_(static_cast<int>(joint_weights.size())) {
  if (priority.size() != weight.size()) throw std::invalid_argument("VelocitySolver: one weight per row");
  if (!inequality.empty() && inequality.size() != priority.size())
    throw std::invalid_argument("VelocitySolver: the inequality mask has one entry per row");
  auto isIneq = [&](std::size_t i) { return !inequality.empty() && inequality[i] != 0; };
  if (velocity_limits.size() != n_) throw std::invalid_argument("VelocitySolver: one velocity limit per joint");
  rows_ = static_cast<int>(priority.size());
  std::map<int, std::vector<int>> by_priority, ineq_by_priority;
  for (std::size_t i = 0; i < priority.size(); ++i) {
    by_priority[priority[i]];  // a level for every priority, of equality rows or not
    (isIneq(i) ? ineq_by_priority : by_priority)[priority[i]].push_back(static_cast<int>(i));
  }
  row_place_.assign(priority.size(), {0, -1});
  for (const auto& [p, rows] : by_priority) {
    for (int r : ineq_by_priority[p]) {
      row_place_[static_cast<std::size_t>(r)] = {static_cast<int>(levels_.size()), -1};  // no weight
      ineq_row_.push_back(r);
    }
    ineq_end_.push_back(static_cast<int>(ineq_row_.size()));
    for (std::size_t i = 0; i < rows.size(); ++i)
      row_place_[static_cast<std::size_t>(rows[i])] = {static_cast<int>(levels_.size()), static_cast<int>(i)};
    Level L;
    L.priority = p;
    L.rows = rows;
    const int m = static_cast<int>(rows.size());
    L.sqrt_weight.resize(m);
    for (int i = 0; i < m; ++i) L.sqrt_weight[i] = std::sqrt(weight[static_cast<std::size_t>(rows[static_cast<std::size_t>(i)])]);
    sizeLevel(L, m, n_);
    levels_.push_back(std::move(L));
  }
  inv_sqrt_wq_ = joint_weights.cwiseSqrt().cwiseInverse();
  sqrt_wq_ = joint_weights.cwiseSqrt();
  vmax_ = velocity_limits * options.velocity_limit_factor;
  x_.resize(n_);
  dx_.resize(n_);
  g_.resize(n_);
  N_.setIdentity(n_, n_);  // stays so with one level (the unbounded solve)
  for (Eigen::VectorXd* v : {&xlo_, &xhi_, &x_prev_, &x1_, &beta_, &best_a_, &best_beta_}) v->setZero(n_);
  for (Eigen::MatrixXd* M : {&N_prev_, &best_N_}) M->setZero(n_, n_);
  const int nb = n_ + static_cast<int>(ineq_row_.size());  // bounds: joints and inequality rows
  fix_.assign(static_cast<std::size_t>(nb), 0);
  for (Eigen::VectorXd* v : {&c_, &dw_, &evw_, &tw_, &mu_, &sns_c_}) v->setZero(nb);
  for (Eigen::VectorXd* v : {&qp_x_, &sns_x_}) v->setZero(n_);
  sns_N_.setZero(n_, n_);
  int max_rows = 1;
  for (const Level& L : levels_) max_rows = std::max(max_rows, static_cast<int>(L.rows.size()));
  PA_.setZero(max_rows, n_);
  PG_.setZero(max_rows, max_rows);
  PU_.setZero(max_rows, max_rows);
  Pev_.setZero(max_rows);
  // The active set's phase 1: a level of the inequality rows (unit weights).
  const int q = static_cast<int>(ineq_row_.size());
  phase1_.rows.assign(static_cast<std::size_t>(q), 0);
  phase1_.sqrt_weight.setOnes(q);
  sizeLevel(phase1_, q, n_);
  phase1_row_.assign(static_cast<std::size_t>(q), 0);
  sns_fix_.assign(static_cast<std::size_t>(nb), 0);
  NW_.setZero(n_, nb);
  Gw_.setZero(nb, nb);
  Uw_.setZero(nb, nb);
  ion_.assign(ineq_row_.size(), 0);
  seed_.assign(ineq_row_.size(), 0);
  seed_c_.setZero(static_cast<Eigen::Index>(ineq_row_.size()));
  C_.setZero(static_cast<Eigen::Index>(ineq_row_.size()), n_);
  clo_.setZero(static_cast<Eigen::Index>(ineq_row_.size()));
  chi_.setZero(static_cast<Eigen::Index>(ineq_row_.size()));
  // The box path's workspaces (velocity_solver_box.cpp): the stacked rows of every level.
  const int R = std::max(rows_, 1);
  for (Eigen::MatrixXd* M : {&bx_S_, &bx_SF_, &bx_At_, &bx_K_}) M->setZero(R, n_);
  for (Eigen::MatrixXd* M : {&bx_G_, &bx_LU_, &bx_LA_, &bx_V_, &bx_E_, &bx_M_}) M->setZero(R, R);
  bx_P_.setZero(n_, n_);
  for (Eigen::VectorXd* v : {&bx_y_, &bx_yb_, &bx_r_, &bx_ev_, &bx_u_, &bx_u0_}) v->setZero(R);
  for (Eigen::VectorXd* v : {&bx_t_, &bx_w_, &bx_w2_}) v->setZero(std::max(R, n_));
  for (Eigen::VectorXd* v : {&bx_v_, &bx_d_, &bx_seed_x_}) v->setZero(n_);
  bx_free_.assign(static_cast<std::size_t>(n_), 0);
  bx_fixed_.assign(static_cast<std::size_t>(n_), 0);
  bx_hold_.assign(static_cast<std::size_t>(n_), 0);
}

template <bool kFull>
bool VelocitySolver::solveWellConditioned(Level& L, int m, double eps, double tol2, bool last) {
  // The fast path (MATH.md "Control"): if G - t^2 I is positive definite, with t^2 above both
  // the damping threshold eps^2 and the rank tolerance (absolute, and relative to rounding in
  // G: trace(G) >= lambda_max bounds the Jacobi path's zero2 from above), then every
  // eigenvalue of G exceeds t^2: no damping (lambda = 0) and full rank, so the Jacobi path
  // would compute x += A~^T G^-1 r and N -= A~^T G^-1 A~ exactly; here by Cholesky, G = L L^T.
  auto&& G = corner<kFull>(L.G, m);
  auto&& C = corner<kFull>(L.C, m);
  auto coef = L.coef.head(m);  // coef holds max(m, n): always a segment (no resize)
  auto&& r = head<kFull>(L.r, m);
  auto&& Atil = topRows<kFull>(L.Atil, m);
  const double t2 = std::max({eps * eps, tol2, 64.0 * std::numeric_limits<double>::epsilon() * G.trace()});
  if (!choleskyAboveShift(G, C, t2)) return false;
  // x += A~^T G^-1 r, G^-1 r = L^-T L^-1 r
  coef = r;
  forwardSubstitute(C, coef);
  backwardSubstitute(C, coef);
  dx_.noalias() = Atil.transpose().lazyProduct(coef);
  x_ += dx_;
  beta_pending_ = want_beta_ ? 1 : 0;  // computed by levelBeta where the bounded solve needs it
  // The level's residual after its own solution (lower levels cannot change it).
  r = head<kFull>(L.bhat, m);
  r.noalias() -= topRows<kFull>(L.Ahat, m).lazyProduct(x_);
  // N -= A~^+ A~ = (L^-1 A~)^T (L^-1 A~): only if a lower level follows.
  if (!last) {
    auto UtA = L.UtA.topRows(m);
    UtA = Atil;
    forwardSubstitute(C, UtA);
    L.tmp.noalias() = UtA.transpose().lazyProduct(UtA);
    N_ -= L.tmp;
  }
  return true;
}

int VelocitySolver::solveByEigen(Level& L, int m, int dof, SolveReport& rep, bool last, bool formed) {
  const double eps = opt_.damping_threshold, lmax2 = opt_.max_damping * opt_.max_damping;
  const double tol2 = opt_.rank_tolerance * opt_.rank_tolerance;
  // Rows form: G = A~ A~^T (m x m), eigenvectors u_i in row space. Normal form, for more rows
  // than joints: G = A~^T A~ (n x n), eigenvectors v_i in joint space. The non-zero eigenvalues
  // s_i^2 are the same; with A~ = U S V^T,
  //   x += V diag(s / (s^2 + lambda^2)) U^T r = A~^T U diag(1 / (s^2 + lambda^2)) U^T r
  //                                           = V diag(1 / (s^2 + lambda^2)) V^T A~^T r,
  //   N -= V_r V_r^T = (U_r^T A~)^T diag(1 / s^2) (U_r^T A~)   (the rank directions).
  const bool normal = m > n_;
  const int d = normal ? n_ : m;
  auto Atil = L.Atil.topRows(m);
  auto r = L.r.head(m);
  auto G = L.G.topLeftCorner(d, d);
  auto U = L.U.topLeftCorner(d, d);
  auto ev = L.ev.head(d);
  auto coef = L.coef.head(d);
  auto Utr = L.Utr.head(d);
  if (normal)
    G.noalias() = Atil.transpose().lazyProduct(Atil);
  else if (!formed)
    G.noalias() = Atil.lazyProduct(Atil.transpose());
  // Eigenvalues ascending; G is overwritten. Warm started from the last solve's eigenvectors
  // of the same size (A changes little from one control cycle to the next): same accuracy,
  // fewer sweeps.
  if (L.warm == d)
    (void)symmetricEigenWarm(G, ev, U, L.work.topLeftCorner(d, d));
  else
    (void)symmetricEigen(G, ev, U);
  L.warm = ev.allFinite() ? d : 0;

  // sigma_min among the min(m, dof) largest singular values; the others are structural zeros.
  const int meaningful = std::min(m, dof);
  double sigma_min = 0.0;
  if (meaningful > 0) sigma_min = std::sqrt(std::max(ev[d - meaningful], 0.0));
  double lambda2 = 0.0;
  if (meaningful > 0 && sigma_min < eps) {
    const double ratio = sigma_min / eps;
    lambda2 = lmax2 * (1.0 - ratio * ratio);
    if (lambda2 > 0) rep.damped = true;
  }
  if (meaningful > 0) rep.sigma_min = std::min(rep.sigma_min, sigma_min);

  // Over the non-zero singular values: at most the `meaningful` largest, and above the rank
  // tolerance (absolute, and relative to the rounding noise of the eigenvalues of G, about
  // eps * |G|).
  const double zero2 = std::max(tol2, 64.0 * std::numeric_limits<double>::epsilon() * std::max(ev[d - 1], 0.0));
  auto s2 = [&](int i) { return (i >= d - meaningful && ev[i] > zero2) ? ev[i] : 0.0; };
  if (normal) {
    g_.noalias() = Atil.transpose().lazyProduct(r);
    Utr.noalias() = U.transpose().lazyProduct(g_);
  } else {
    Utr.noalias() = U.transpose().lazyProduct(r);
  }
  int rank = 0;
  for (int i = 0; i < d; ++i) {
    const double si2 = s2(i);
    if (si2 > 0) ++rank;
    const double den = si2 + lambda2;
    coef[i] = (si2 > 0 && den > 0) ? Utr[i] / den : 0.0;
  }
  auto UtA = L.UtA.topRows(d);
  if (normal) {
    dx_.noalias() = U.lazyProduct(coef);
  } else {
    UtA.noalias() = U.transpose().lazyProduct(Atil);  // rows: u_i^T A~
    dx_.noalias() = UtA.transpose().lazyProduct(coef);
  }
  x_ += dx_;
  // beta is left to levelBeta: U, A~ and the damping stay as they are until the next solve.
  L.eig_lambda2 = lambda2;
  L.eig_zero2 = zero2;
  L.eig_meaningful = meaningful;
  beta_pending_ = want_beta_ ? 2 : 0;

  // The level's residual after its own solution (lower levels cannot change it).
  r = L.bhat.head(m);
  r.noalias() -= L.Ahat.topRows(m).lazyProduct(x_);

  if (!last) {  // N -= the projector onto the level's row space
    for (int i = 0; i < d; ++i) {
      const double si2 = s2(i);
      if (normal) {
        if (si2 > 0) UtA.row(i) = U.col(i).transpose();
        else UtA.row(i).setZero();
      } else {
        if (si2 > 0) UtA.row(i) /= std::sqrt(si2);
        else UtA.row(i).setZero();
      }
    }
    L.tmp.noalias() = UtA.transpose().lazyProduct(UtA);
    N_ -= L.tmp;
  }
  return rank;
}

template <bool kFull>
int VelocitySolver::solveLevel(Level& L, int m, int dof, bool first, bool last, SolveReport& rep) {
  const double eps = opt_.damping_threshold;
  const double tol2 = opt_.rank_tolerance * opt_.rank_tolerance;
  auto&& Ahat = topRows<kFull>(L.Ahat, m);
  auto&& Atil = topRows<kFull>(L.Atil, m);
  auto&& r = head<kFull>(L.r, m);
  if (first)
    Atil = Ahat;
  else
    Atil.noalias() = Ahat.lazyProduct(N_);
  r = head<kFull>(L.bhat, m);
  if (!first) r.noalias() -= Ahat.lazyProduct(x_);  // x = 0 before the first level
  int rank = 0;
  const bool formed = opt_.cholesky_fast_path && m <= dof;  // G = A~ A~^T, for the fast path
  if (formed) corner<kFull>(L.G, m).noalias() = Atil.lazyProduct(Atil.transpose());
  if (formed && solveWellConditioned<kFull>(L, m, eps, tol2, last)) {
    // sigma_min is known only to exceed the threshold: report the threshold (a bound).
    rep.sigma_min = std::min(rep.sigma_min, eps);
    rep.sigma_min_bounded = true;
    rank = m;
  } else {
    rank = solveByEigen(L, m, dof, rep, last, formed);
  }
  if (r.cwiseAbs().maxCoeff() > opt_.residual_tolerance) {
    rep.level_not_achieved = true;
    if (rep.worst_level == 0) rep.worst_level = L.priority;
  }
  return rank;
}

const Eigen::VectorXd& VelocitySolver::levelBeta(Level& L, int m) {
  auto Atil = L.Atil.topRows(m);
  if (beta_pending_ == 1) {  // the fast path's factor G = C C^T is still in L.C: beta = A~^T G^-1 b^
    auto cb = L.coef_b.head(m);
    cb = L.bhat.head(m);
    const auto C = L.C.topLeftCorner(m, m);
    forwardSubstitute(C, cb);
    backwardSubstitute(C, cb);
    beta_.noalias() = Atil.transpose().lazyProduct(cb);
  } else if (beta_pending_ == 2) {  // the eigen path's U and damping, as solveByEigen applied them to r
    const bool normal = m > n_;
    const int d = normal ? n_ : m;
    const auto U = L.U.topLeftCorner(d, d);
    const auto ev = L.ev.head(d);
    auto cb = L.coef_b.head(d);
    auto Utb = L.Utr.head(d);
    if (normal) {
      g_.noalias() = Atil.transpose().lazyProduct(L.bhat.head(m));
      Utb.noalias() = U.transpose().lazyProduct(g_);
    } else {
      Utb.noalias() = U.transpose().lazyProduct(L.bhat.head(m));
    }
    for (int i = 0; i < d; ++i) {
      const double si2 = (i >= d - L.eig_meaningful && ev[i] > L.eig_zero2) ? ev[i] : 0.0, den = si2 + L.eig_lambda2;
      cb[i] = (si2 > 0 && den > 0) ? Utb[i] / den : 0.0;
    }
    if (normal) {
      beta_.noalias() = U.lazyProduct(cb);
    } else {
      g_.head(d).noalias() = U.lazyProduct(cb);  // A~^T U diag(1 / (s^2 + lambda^2)) U^T b^ (d = m)
      beta_.noalias() = Atil.transpose().lazyProduct(g_.head(m));
    }
  }
  beta_pending_ = 0;
  return beta_;
}

bool VelocitySolver::setWeight(int row, double weight) {
  if (row < 0 || row >= rows_ || !(weight > 0) || !std::isfinite(weight)) return false;
  const auto [level, index] = row_place_[static_cast<std::size_t>(row)];
  if (index < 0) return false;  // an inequality row has no weight
  levels_[static_cast<std::size_t>(level)].sqrt_weight[index] = std::sqrt(weight);
  return true;
}

int VelocitySolver::packLevel(Level& L, const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active) {
  int m = 0;
  for (std::size_t i = 0; i < L.rows.size(); ++i) {
    const int row = L.rows[i];
    if (active && !active[row]) continue;
    L.Ahat.row(m) = L.sqrt_weight[static_cast<Eigen::Index>(i)] * A.row(row).cwiseProduct(inv_sqrt_wq_.transpose());
    L.bhat[m] = L.sqrt_weight[static_cast<Eigen::Index>(i)] * b[row];
    ++m;
  }
  return m;
}

int VelocitySolver::runLevel(Level& L, int m, int dof, bool first, bool last, SolveReport& rep) {
  return m == static_cast<int>(L.rows.size()) ? solveLevel<true>(L, m, dof, first, last, rep)
                                              : solveLevel<false>(L, m, dof, first, last, rep);
}

SolveReport VelocitySolver::solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, Eigen::VectorXd& qdot) {
  return solve(A, b, nullptr, qdot);
}

SolveReport VelocitySolver::solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active,
                                  Eigen::VectorXd& qdot) {
  SolveReport rep;
  rep.sigma_min = 1e300;
  if (A.rows() != rows_ || A.cols() != n_ || b.size() != rows_ || qdot.size() != n_ || !A.allFinite() ||
      !b.allFinite()) {
    if (qdot.size() == n_) qdot.setZero();
    rep.status = SolverStatus::Failed;
    return rep;
  }
  x_.setZero();
  // N_ = I (read by the levels after the first only), as setZero and a diagonal, here and in the
  // bounded solves: the same values, and no per-coefficient test (setIdentity's, a branch, cost
  // the bounded solve 5% of its time where no bound is reached at some code addresses:
  // docs/design.md 11f).
  if (levels_.size() > 1 || n_modified_) N_.setZero(), N_.diagonal().setOnes();
  n_modified_ = false;
  int dof = n_;  // dimension of the remaining null space
  bool first = true;  // no level has acted yet: x = 0, N = I

  // Products are coefficient-based (lazyProduct): at these sizes (m <= ~10, n <= ~10) Eigen's
  // blocked GEMM/GEMV kernels cost more in set-up than the arithmetic.
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    Level& L = levels_[k];
    const int m = packLevel(L, A, b, active);
    if (m == 0) continue;  // a level without active rows costs nothing
    const bool last = k + 1 == levels_.size();
    const int rank = runLevel(L, m, dof, first, last, rep);
    first = false;
    if (!last) dof -= rank;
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
