// The box path's face (docs/design.md 11f; the algorithm around it: velocity_solver_box.cpp):
// one pass or iterate of a level in reduced coordinates, the stacked Cholesky of the rows
// above and the level's rows on the free joints, or the general eigen path's damped solve in
// null(U_F) (boxDampedSolve); and the rows above's factor (boxUpperFactor).
#include <algorithm>
#include <cmath>
#include <limits>

#include "itasc/solver/cholesky.hpp"
#include "itasc/solver/symmetric_eigen.hpp"
#include "itasc/solver/velocity_solver.hpp"
#include "bounded_common.hpp"
#include "box_kernels.hpp"

namespace itasc {

using box::cornerView;
using box::headView;
using box::nullDirection3;
using box::partialCholesky;
using box::smallEigenvalues;

bool VelocitySolver::boxUpperFactor() {
  const int p = bx_p_;
  if (p == 0) return true;
  auto L = bx_LU_.topLeftCorner(p, p);
  for (int a = 0; a < p; ++a)
    for (int b = 0; b <= a; ++b) {
      double s = 0.0;
      for (int j = 0; j < n_; ++j)
        if (!bx_fixed_[static_cast<std::size_t>(j)]) s += bx_S_(a, j) * bx_S_(b, j);
      L(a, b) = s;
    }
  int rank = 0;
  return partialCholesky(L, p, p, rank);
}

int VelocitySolver::boxDampedSolve(const Eigen::Ref<const Eigen::MatrixXd>& At, int m, int f, int meaningful,
                                   bool normal, const Eigen::VectorXd& target, bool want_beta, SolveReport& rep) {
  // The size d of M (below) as a compile-time size up to 3, as boxFace's q: the same bits.
  switch (normal ? f : m) {
    case 1: return boxDampedSolveD<1>(At, m, f, meaningful, normal, target, want_beta, rep);
    case 2: return boxDampedSolveD<2>(At, m, f, meaningful, normal, target, want_beta, rep);
    case 3: return boxDampedSolveD<3>(At, m, f, meaningful, normal, target, want_beta, rep);
    default: return boxDampedSolveD<0>(At, m, f, meaningful, normal, target, want_beta, rep);
  }
}

template <int D>
int VelocitySolver::boxDampedSolveD(const Eigen::Ref<const Eigen::MatrixXd>& At, int m, int f, int meaningful,
                                    bool normal, const Eigen::VectorXd& target, bool want_beta, SolveReport& rep) {
  // The general eigen path (solveByEigen) on A~ (m x f, the level in null(U_F)), its residual
  // in bx_r_: dF (bx_t_) += the damped pseudoinverse's step, beta_ on the free joints. Rows
  // form M = A~ A~^T (m x m), or, without rows above and fewer free joints than rows, the normal
  // form M = A~^T A~ (f x f): the same non-zero eigenvalues s_i^2, the smaller matrix. Where
  // M is at most 3 x 3, its closed-form eigenvalues are accurate (below) and every meaningful
  // one is clear of the rank threshold (100 x zero2), or one is clearly below it (dropped, a
  // 3 x 3 rows form), the step is (M + lambda^2 I)^-1 by Cholesky over the kept directions,
  // lambda from those eigenvalues; else by the Jacobi eigen-decomposition, as the general
  // path. Returns the level's rank. Called by boxFace only, after its fast path declined: with
  // no rows above (bx_p_ == 0) At is boxFace's S_F, and the rows form takes M from boxFace's
  // Gram matrix, which that decline leaves untouched.
  const double eps = opt_.damping_threshold, tol2 = opt_.rank_tolerance * opt_.rank_tolerance;
  const int d = D > 0 ? D : (normal ? f : m);
  // d x d and d views of the workspaces, fixed-size for D > 0 (y and yt below are d long: the
  // rows form's d is m).
  auto M = cornerView<D>(bx_E_, d);
  if (normal)
    M.noalias() = At.transpose().lazyProduct(At);
  else if (bx_p_ == 0)  // no rows above: boxFace's S_F S_F^T (lower triangle), untouched, is A~ A~^T
    M = bx_G_.topLeftCorner(m, m).selfadjointView<Eigen::Lower>();
  else
    M.noalias() = At.lazyProduct(At.transpose());
  auto ev = headView<D>(bx_ev_, d);
  auto jacobi = [&] {
    auto Mc = bx_M_.topLeftCorner(d, d);
    Mc = M;
    (void)symmetricEigen(Mc, bx_ev_.head(d), bx_V_.topLeftCorner(d, d));
  };
  // The closed-form eigenvalues where they are as accurate as Jacobi's (to rounding in M): 1 x
  // 1 and 2 x 2 always; 3 x 3 where no two are within 1e-3 ev_max (the cubic's roots lose
  // accuracy where two are close: 1e-9 ev_max was seen).
  bool closed = false;
  if (d <= 3) {
    smallEigenvalues(M, d, ev);
    closed = d < 3 || (ev[1] - ev[0] > 1e-3 * ev[2] && ev[2] - ev[1] > 1e-3 * ev[2]);
  }
  if (!closed) jacobi();
  double zero2 = std::max(tol2, 64.0 * std::numeric_limits<double>::epsilon() * std::max(ev[d - 1], 0.0));
  // A 3 x 3 rows form with one eigenvalue at rounding (a level rank short on F): its direction
  // v0, the normalised largest cross product of two columns of M, and its Rayleigh quotient
  // (accurate to rounding in M, as Jacobi's eigenvalue): dropped where that is clearly below zero2.
  bool dropped = false;
  Eigen::Vector3d v0 = Eigen::Vector3d::Zero();
  constexpr bool kMayDrop = D == 0 || D == 3;  // only a 3 x 3 M drops a direction (d == 3 below)
  if constexpr (kMayDrop) {
    if (closed && d == 3 && !normal && meaningful == 3 && !(ev[0] > 100.0 * zero2) && ev[1] > 100.0 * zero2) {
      const Eigen::Matrix3d M3 = M;
      v0 = nullDirection3(M3);
      if (v0.squaredNorm() > 0.0) {
        v0.normalize();
        const double rq = v0.dot(M3 * v0);
        if (rq <= 0.01 * zero2) dropped = true, ev[0] = rq;
      }
    }
  }
  double sigma_min = 0.0, lambda2 = 0.0;
  auto damping = [&] {  // solveByEigen's: sigma_min among the meaningful, lambda^2 from it
    sigma_min = std::sqrt(std::max(ev[d - meaningful], 0.0));
    lambda2 = 0.0;
    if (sigma_min < eps) {
      const double ratio = sigma_min / eps;
      lambda2 = opt_.max_damping * opt_.max_damping * (1.0 - ratio * ratio);
    }
  };
  auto report = [&] {
    if (lambda2 > 0) rep.damped = true;
    rep.sigma_min = std::min(rep.sigma_min, sigma_min);
  };
  damping();
  auto dF = bx_t_.head(f);
  auto res = bx_r_.head(m);
  if (closed && meaningful == d && (ev[0] > 100.0 * zero2 || dropped)) {
    // (M + lambda^2 I)^-1 over the directions kept: a dropped v0 is lifted to ev_max (any
    // positive value would do) and projected out of the right-hand side.
    auto F = cornerView<D>(bx_V_, d);
    F = M;
    F.diagonal().array() += lambda2;
    if constexpr (kMayDrop)
      if (dropped) F.noalias() += ev[d - 1] * (v0 * v0.transpose());
    if (choleskyInPlace(F)) {
      // c = A~^# (lambda) rhs in joint space (f), for the residual and, where wanted, for the
      // target (beta), both right-hand sides through one pair of substitutions.
      auto c = bx_w_.head(f);
      if (normal) {
        auto v = bx_w2_.head(f);
        v.noalias() = At.transpose().lazyProduct(res);
        if (want_beta) {
          c.noalias() = At.transpose().lazyProduct(target.head(m));
          choleskySolve2(F, v, c);
          for (int j = 0; j < f; ++j) beta_[bx_free_[static_cast<std::size_t>(j)]] = c[j];
        } else {
          forwardSubstitute(F, v);
          backwardSubstitute(F, v);
        }
        dF += v;
      } else {
        auto y = headView<D>(bx_w2_, d);
        y = res;
        if constexpr (kMayDrop)
          if (dropped) y -= v0.dot(y) * v0;
        if (want_beta) {
          auto yt = headView<D>(bx_yb_, d);
          yt = target.head(m);
          if constexpr (kMayDrop)
            if (dropped) yt -= v0.dot(yt) * v0;
          choleskySolve2(F, y, yt);
          c.noalias() = At.transpose().lazyProduct(yt);
          for (int j = 0; j < f; ++j) beta_[bx_free_[static_cast<std::size_t>(j)]] = c[j];
        } else {
          forwardSubstitute(F, y);
          backwardSubstitute(F, y);
        }
        dF.noalias() += At.transpose().lazyProduct(y);
      }
      report();
      return meaningful - (dropped ? 1 : 0);
    }
  }
  if (closed) {  // the Jacobi decomposition after all, and the damping from its eigenvalues
    jacobi();
    zero2 = std::max(tol2, 64.0 * std::numeric_limits<double>::epsilon() * std::max(ev[d - 1], 0.0));
    damping();
  }
  report();
  const auto V = cornerView<D>(bx_V_, d);
  auto coef = headView<D>(bx_yb_, d);
  auto weigh = [&] {
    for (int i = 0; i < d; ++i) {
      const double si2 = (i >= d - meaningful && ev[i] > zero2) ? ev[i] : 0.0, den = si2 + lambda2;
      coef[i] = (si2 > 0 && den > 0) ? coef[i] / den : 0.0;
    }
  };
  int rank = 0;
  for (int i = 0; i < d; ++i) rank += i >= d - meaningful && ev[i] > zero2;
  auto apply = [&](const auto& rhs_k, auto&& out) {  // out = A~^# (lambda) rhs_k (f)
    auto w = bx_w2_.head(std::max(m, f));
    if (normal) {
      w.head(f).noalias() = At.transpose().lazyProduct(rhs_k);
      coef.noalias() = V.transpose().lazyProduct(w.head(f));
      weigh();
      out.noalias() = V.lazyProduct(coef);
    } else {
      coef.noalias() = V.transpose().lazyProduct(rhs_k);
      weigh();
      w.head(m).noalias() = V.lazyProduct(coef);
      out.noalias() = At.transpose().lazyProduct(w.head(m));
    }
  };
  if (want_beta) {
    auto bF = bx_w_.head(f);
    apply(target.head(m), bF);
    for (int j = 0; j < f; ++j) beta_[bx_free_[static_cast<std::size_t>(j)]] = bF[j];
  }
  auto step = bx_w_.head(f);
  apply(res, step);
  dF += step;
  return rank;
}

void VelocitySolver::boxFix(bool with_hold) {
  for (int j = 0; j < n_; ++j) {
    bx_fixed_[static_cast<std::size_t>(j)] = with_hold ? bx_hold_[static_cast<std::size_t>(j)] : 0;
    bx_v_[j] = x_prev_[j];
  }
  for (int c = 0; c < nfix_; ++c) {
    const int j = fix_[static_cast<std::size_t>(c)];
    bx_fixed_[static_cast<std::size_t>(j)] = 1;
    bx_v_[j] = c_[c];
  }
}

int VelocitySolver::boxFace(Level& L, int m, const Eigen::VectorXd& target, int stop_rank, bool want_beta,
                            SolveReport& rep) {
  // The stacked rows' count q = p + m as a compile-time size up to 4 (their Gram matrix, factor
  // and right-hand sides as fixed-size views: the loops over q unrolled; the same arithmetic in
  // the same order, so the same bits as the dynamic-size face, boxFaceQ<0>).
  switch (bx_p_ + m) {
    case 1: return boxFaceQ<1>(L, m, target, stop_rank, want_beta, rep);
    case 2: return boxFaceQ<2>(L, m, target, stop_rank, want_beta, rep);
    case 3: return boxFaceQ<3>(L, m, target, stop_rank, want_beta, rep);
    case 4: return boxFaceQ<4>(L, m, target, stop_rank, want_beta, rep);
    default: return boxFaceQ<0>(L, m, target, stop_rank, want_beta, rep);
  }
}

template <int Q>
int VelocitySolver::boxFaceQ(Level& L, int m, const Eigen::VectorXd& target, int stop_rank, bool want_beta,
                             SolveReport& rep) {
  const int p = bx_p_, q = Q > 0 ? Q : p + m;
  // Plain loops over the column-major workspaces from here to the factor (sizes are a few rows
  // and joints: Eigen's dynamic-size expressions cost more than their arithmetic here).
  const Eigen::Index ls = bx_S_.outerStride(), lf = bx_SF_.outerStride(), lg = bx_G_.outerStride();
  const double* S = bx_S_.data();
  const double* xp = x_prev_.data();
  double* x = x_.data();
  // rhs = (u; r): u = -U_W d_W, r = b^ - A^ x_{k-1} - A^_W d_W, joint by joint; x = x_{k-1}
  // with the fixed joints at their values; F the free joints.
  double* rhs_p = bx_y_.data();
  for (int a = 0; a < p; ++a) rhs_p[a] = 0.0;
  for (int i = 0; i < m; ++i) rhs_p[p + i] = target[i];
  int f = 0;
  for (int j = 0; j < n_; ++j) {
    const double* col = S + j * ls;
    const double xj = xp[j];
    for (int i = p; i < q; ++i) rhs_p[i] -= col[i] * xj;
    if (!bx_fixed_[static_cast<std::size_t>(j)]) {
      bx_free_[static_cast<std::size_t>(f++)] = j;
      x[j] = xj;
      continue;
    }
    const double d = bx_v_[j] - xj;
    x[j] = bx_v_[j];
    if (d != 0.0)
      for (int a = 0; a < q; ++a) rhs_p[a] -= d * col[a];
  }
  auto rhs = headView<Q>(bx_y_, q);  // fixed-size views where the face's size is known at compile time
  // S_F, and the lower triangle of G = S_F S_F^T as a sum of the free columns' outer products.
  double* SFp = bx_SF_.data();
  double* Gp = bx_G_.data();
  for (int b = 0; b < q; ++b)
    for (int a = b; a < q; ++a) Gp[b * lg + a] = 0.0;
  for (int c = 0; c < f; ++c) {
    const double* col = S + bx_free_[static_cast<std::size_t>(c)] * ls;
    double* out = SFp + c * lf;
    for (int a = 0; a < q; ++a) out[a] = col[a];
    for (int b = 0; b < q; ++b) {
      const double cb = col[b];
      double* g = Gp + b * lg;
      for (int a = b; a < q; ++a) g[a] += col[a] * cb;
    }
  }
  auto SF = bx_SF_.topLeftCorner(q, f);
  auto G = cornerView<Q>(bx_G_, q);
  int rank_u = 0;
  if (!partialCholesky(G, p, q, rank_u)) return kBoxBail;
  const int freedom = f - rank_u;  // the directions null(U_F) leaves the level
  if (freedom < m && freedom < stop_rank) return freedom;  // a rank stop: no solve needed
  if (rank_u < p) bx_u0_.head(p) = rhs.head(p);  // to check the dependent rows are held
  const double eps = opt_.damping_threshold, tol2 = opt_.rank_tolerance * opt_.rank_tolerance;
  auto dF = bx_t_.head(f);
  if (want_beta) beta_.setZero();
  int rank = 0;
  // Full row rank where the Schur complement A~ A~^T - t^2 I is positive definite (the general
  // fast path's test): one stacked solve, d_F = S_F^T G^-1 (u; r).
  bool exact = false;
  if (freedom >= m && opt_.cholesky_fast_path) {
    auto Sig = G.bottomRightCorner(m, m);
    auto F = bx_E_.topLeftCorner(m, m);
    const double t2 = std::max({eps * eps, tol2, 64.0 * std::numeric_limits<double>::epsilon() * Sig.trace()});
    if (m == 1) {
      exact = Sig(0, 0) > t2 && std::isfinite(Sig(0, 0));
      if (exact) Sig(0, 0) = std::sqrt(Sig(0, 0));
    } else {
      exact = choleskyAboveShift(Sig, F, t2);
      if (exact) Sig.template triangularView<Eigen::Lower>() = F.template triangularView<Eigen::Lower>();
    }
  }
  if (exact) {
    if (want_beta) {  // the residual's and the target's right-hand sides through one pair of substitutions
      auto yb = headView<Q>(bx_yb_, q);
      yb.head(p).setZero();
      yb.tail(m) = target.head(m);
      choleskySolve2(G, rhs, yb);
      const double* y = yb.data();
      for (int c = 0; c < f; ++c) {
        const double* col = SFp + c * lf;
        double t = 0.0;
        for (int a = 0; a < q; ++a) t += col[a] * y[a];
        beta_[bx_free_[static_cast<std::size_t>(c)]] = t;
      }
    } else {
      forwardSubstitute(G, rhs);
      backwardSubstitute(G, rhs);
    }
    for (int c = 0; c < f; ++c) {
      const double* col = SFp + c * lf;
      double t = 0.0;
      for (int a = 0; a < q; ++a) t += col[a] * rhs_p[a];
      dF[c] = t;
    }
    rank = m;
    rep.sigma_min = std::min(rep.sigma_min, eps);  // known only to exceed the threshold
    rep.sigma_min_bounded = true;
  } else {
    // The general eigen path in null(U_F): d_F = d0 + A~^T V diag(1 / (s^2 + lambda^2)) V^T
    // (r - A^_F d0) over the level's rank directions, d0 = U_F^T (U_F U_F^T)^+ u, A~ = A^_F P,
    // P = I - K^T K, K = L_UU^+ U_F, A~ A~^T = V diag(s^2) V^T; damped as that path damps.
    const auto LU = G.topLeftCorner(p, p);
    auto K = bx_At_.topLeftCorner(p, f);
    K = SF.topRows(p);
    forwardSubstitute(LU, K);
    auto z = bx_u_.head(p);
    z = rhs.head(p);
    forwardSubstitute(LU, z);
    dF.noalias() = K.transpose().lazyProduct(z);
    const int meaningful = std::min(m, freedom);  // the others are structural zeros
    if (meaningful > 0) {
      auto res = bx_r_.head(m);
      res = rhs.tail(m);
      if (p > 0) {
        auto At = bx_At_.block(p, 0, m, f);
        auto P = bx_P_.topLeftCorner(f, f);
        P.setIdentity();
        P.noalias() -= K.transpose().lazyProduct(K);
        At.noalias() = SF.bottomRows(m).lazyProduct(P);
        res.noalias() -= SF.bottomRows(m).lazyProduct(dF);
        rank = boxDampedSolve(At, m, f, meaningful, false, target, want_beta, rep);
      } else {  // no rows above: P = I, A~ = S_F
        rank = boxDampedSolve(SF, m, f, meaningful, freedom < m, target, want_beta, rep);
      }
    }
  }
  // A dependent row above is held where its rhs agrees with the rows it depends on (the
  // saturation is reachable in the null space); else the general path's least squares: declined.
  for (int j = 0; j < p && rank_u < p; ++j)
    if (G(j, j) == 0.0 && !(std::abs(SF.row(j).dot(dF) - bx_u0_[j]) <= 1e-9 * (1.0 + std::abs(bx_u0_[j]))))
      return kBoxBail;
  for (int c = 0; c < f; ++c) x[bx_free_[static_cast<std::size_t>(c)]] += dF[c];
  // The level's residual at its target, joint by joint.
  double* r = bx_r_.data();
  for (int i = 0; i < m; ++i) r[i] = target[i];
  for (int j = 0; j < n_; ++j) {
    const double* col = S + j * ls + p;
    const double xj = x[j];
    for (int i = 0; i < m; ++i) r[i] -= col[i] * xj;
  }
  bool missed = false;  // a residual above the tolerance, or not a number
  for (int i = 0; i < m; ++i) missed = missed || !(std::abs(r[i]) <= opt_.residual_tolerance);
  if (missed) {
    rep.level_not_achieved = true;
    if (rep.worst_level == 0) rep.worst_level = L.priority;
  }
  return rank;
}

}  // namespace itasc
