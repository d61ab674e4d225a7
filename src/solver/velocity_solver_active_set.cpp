// The bounded solve's active-set level (docs/design.md 11e): where SNS (velocity_solver_bounds.cpp)
// scales a level without a certificate that the scale is the largest, leaves one of its bounds
// violated, or a saturation of a level above may keep the level from its optimum, the level is
// solved again as the least-squares problem under its bounds that the strictly prioritised
// (lexicographic) optimum solves,
//
//   min ||A^ x - b^||^2  over  x in x_{k-1} + range(N),  xlo <= x <= xhi,
//                              l_g <= c_g x <= u_g  (the inequality rows of the levels <= k),
//
// by a primal active-set method (Nocedal & Wright, "Numerical Optimization", 2nd ed., 2006,
// Algorithm 16.3), in the scaled coordinates x = W_q^1/2 qdot. N is SNS's null space of the
// levels above, or, where one of them saturated a bound, the null space of their rows alone
// (rowsOnlyProjector: their images kept, their saturations among the bounds, so they may be
// released). The working set W (fix_, c_) starts as the independent bounds active at the start
// point; each iterate solves the level with W held at its bounds, exactly as an SNS pass does
// (saturate(), then the level in Nbar: the minimum-norm x_W), then
//   * steps from the current point towards x_W as far as the bounds outside W allow; the bound
//     that blocks the step joins W;
//   * or, where x_W holds every bound, checks the multipliers of W (wrongSignMultiplier): a
//     bound whose multiplier says the level would be served better without it leaves W; none:
//     x_W is the level's optimum under its bounds (KKT).
// The start is a feasible point: SNS's result where it holds every bound, else the state before
// the level where that holds them, else the end of a phase 1 (findFeasiblePoint).
//
// When it need not run (needsActiveSet): at SNS's rank stop, the LP certificate (scaleIsMaximal)
// may show the scale is the largest; before it, where no level above saturated, a dual bound on
// the level's residual over the bounds (fullServiceExcluded, bounded::residualLowerBound) may
// show that no point serves a scaled level in full, so that the active set's result would not
// be kept (SolverOptions::dual_bound).
//
// What is kept: the active-set result replaces SNS's where it serves the level in full (its
// residual that of the level without bounds: SNS's scaling was a false alarm, its saturations
// the wrong ones), where SNS left a bound violated that the active set holds (a hard bound
// comes before the level's equalities), or, where SNS did not scale the level, where its
// residual is smaller. A task scale in (0, 1) that the active set cannot beat to a full
// solution stands: it keeps the direction of the level's motion (a spot slows on its path
// instead of leaving it), and is reported. Bounded work: at most 3 (n + p) + 3 iterations, each
// one saturation and one level solve (then SNS's result stands); nothing allocates.
#include <algorithm>
#include <cmath>
#include <limits>

#include "itasc/solver/cholesky.hpp"
#include "itasc/solver/symmetric_eigen.hpp"
#include "itasc/solver/velocity_solver.hpp"
#include "bounded_common.hpp"

namespace itasc {

using bounded::kInf;
using bounded::merge;
using bounded::slack;

double VelocitySolver::snsResidual(Level& L, int m) {
  auto res = L.coef.head(m);  // coef holds max(m, n): free between level solves
  res = L.bhat0.head(m);
  res.noalias() -= L.Ahat.topRows(m).lazyProduct(x_);
  return res.norm();
}

bool VelocitySolver::needsActiveSet(Level& L, int m) {
  if (!level_held_) return true;
  if (m == 0) return false;  // inequality rows only, held: no objective to improve
  // Served at full target without saturations in SNS's null space: the level's optimum there.
  if (level_fit_ && nfix_ == 0 && !higher_saturated_) return false;
  // At full target L.r is the level's residual; a scaled level's is at s b^.
  stand_res_ = level_fit_ ? L.r.head(m).norm() : snsResidual(L, m);
  const double tol = 1e-8 * (1.0 + L.bhat0.head(m).norm());
  // SNS scaled the level and a dual bound showed that no point serves it in full: the active
  // set's result would not be kept (tryActiveSet keeps a scaled, held level's only in full).
  if (activeSetExcluded()) return false;
  // A saturation above may be what keeps the level from its optimum: only the active set,
  // which may release it, can tell (the certificate of the scale holds in SNS's null space).
  if (higher_saturated_) return stand_res_ > tol;
  const bool full = free_res2_ >= 0.0 && stand_res_ <= std::sqrt(free_res2_) + tol;
  return !full && !scale_maximal_;
}

bool VelocitySolver::tryActiveSet(Level& L, int m, int dof, bool first, bool last, SolveReport& rep, int& taken) {
  auto restoreSns = [&] {
    restoreSnsResult();
    if (!last) N_ = sns_N_;
  };
  // SNS's result, to fall back to.
  keepSnsResult();
  if (!last) sns_N_ = N_;
  if (m > 0) L.bhat.head(m) = L.bhat0.head(m);
  // The null space of the levels above: SNS's, or where a level above saturated a bound, that
  // of their rows alone, the saturations among the bounds the active set works with.
  // (On the last level with seeds N_prev_ is the seeds' Nbar, not the levels above's:
  // recomputed too.)
  const bool rows_only = higher_saturated_ || (last && nseed_ > 0);
  const int dof_qp = rows_only ? rowsOnlyProjector() : dof;
  const double tol = 1e-8 * (1.0 + L.bhat0.head(m).norm());
  if (m == 0) {
    // Inequality rows only, SNS left one violated: any point that holds every bound will do.
    if (findFeasiblePoint(dof_qp)) {
      activeBoundsAt(qp_x_);
      const int rank_w = saturate();  // N_: those bounds held for the levels below
      x_ = qp_x_;
      SolveReport out;
      merge(out, L.priority, rep);
      countSaturated(rep);
      taken = dof - (dof_qp - rank_w);
      return true;
    }
    restoreSns();
    return false;
  }
  // The level's residual without bounds in that null space (SNS's where it is the same, or
  // where SNS's is zero: the rows-only null space contains SNS's).
  double free_res = free_res2_ >= 0.0 ? std::sqrt(free_res2_) : kInf;
  if (rows_only && level_scale_ > 0.0 && level_scale_ < 1.0 && !(free_res <= tol)) {
    nfix_ = 0;
    (void)saturate();
    SolveReport scratch;
    scratch.sigma_min = 1e300;
    want_beta_ = false;
    (void)runLevel(L, m, dof_qp, first, last, scratch);
    free_res = L.r.head(m).norm();
  }
  // The start: SNS's point where it holds every bound, else the state before the level where
  // that holds them; the working set, every bound active there.
  bool start = false;
  if (level_held_) {
    qp_x_ = sns_x_;
    start = true;
  } else if (allBoundsHeld(x_prev_)) {
    qp_x_ = x_prev_;
    start = true;
  } else {
    start = findFeasiblePoint(dof_qp);
  }
  if (start) activeBoundsAt(qp_x_);
  SolveReport out;
  int rank_taken = 0;
  if (start && activeSetLevel(L, m, dof_qp, first, last, out, rank_taken)) {
    const double res = L.r.head(m).norm();
    const bool full = res <= free_res + tol;
    // Kept: a level served in full, a bound held that SNS did not, or a better residual where
    // SNS did not scale the level (it stood still, or served it at full target with fewer
    // joints free): only a task scale in (0, 1) has a direction to keep.
    const bool sns_scaled = level_scale_ > 0.0 && level_scale_ < 1.0;
    if (full || !level_held_ || (!sns_scaled && res < stand_res_ - tol)) {
      ++rep.active_set_levels;
      merge(out, L.priority, rep);
      countSaturated(rep);
      taken = dof - (dof_qp - rank_taken);  // the freedom left below: dof_qp less what the level took
      return true;
    }
  }
  restoreSns();
  return false;
}

bool VelocitySolver::findFeasiblePoint(int dof) {
  // Phase 1: min sum_v (c_v x - bound_v)^2 over the rows v that x_{k-1} violates (at the side
  // each violates), with every other bound held, from x_{k-1}, by the same active-set
  // iteration; a zero minimum is a point on those rows' bounds that holds the rest. (Where the
  // bounds can be held only with some such row strictly inside, this finds none: SNS's
  // result stands.)
  int q = 0;
  for (int g = 0; g < np_; ++g) {
    if (!ion_[static_cast<std::size_t>(g)]) continue;
    const double v = C_.row(g).dot(x_prev_);
    double c = 0.0;
    if (v > chi_[g] + slack(chi_[g])) c = chi_[g];
    else if (v < clo_[g] - slack(clo_[g])) c = clo_[g];
    else continue;
    phase1_.Ahat.row(q) = C_.row(g);
    phase1_.bhat[q] = c;
    phase1_.bhat0[q] = c;
    phase1_row_[static_cast<std::size_t>(q)] = g;
    ion_[static_cast<std::size_t>(g)] = 0;  // out of the bounds while it is the objective
    ++q;
  }
  bool found = false;
  if (q > 0 && allBoundsHeld(x_prev_)) {
    qp_x_ = x_prev_;
    activeBoundsAt(qp_x_);
    SolveReport scratch;
    int t = 0;
    found = activeSetLevel(phase1_, q, dof, false, true, scratch, t) &&
            phase1_.r.head(q).norm() <= 1e-9 * (1.0 + phase1_.bhat.head(q).norm());
  }
  for (int v = 0; v < q; ++v) ion_[static_cast<std::size_t>(phase1_row_[static_cast<std::size_t>(v)])] = 1;
  found = found && allBoundsHeld(x_);
  if (found) qp_x_ = x_;
  return found;
}

int VelocitySolver::rowsOnlyProjector() {
  N_prev_.setZero(), N_prev_.diagonal().setOnes();  // I (velocity_solver.cpp's note)
  int rank = 0;
  const double tol2 = opt_.rank_tolerance * opt_.rank_tolerance;
  for (int j = 0; j < level_index_; ++j) {
    const Level& H = levels_[static_cast<std::size_t>(j)];
    const int m = H.packed;
    if (m == 0) continue;
    auto At = PA_.topRows(m);
    auto G = PG_.topLeftCorner(m, m);
    auto U = PU_.topLeftCorner(m, m);
    auto ev = Pev_.head(m);
    At.noalias() = H.Ahat.topRows(m).lazyProduct(N_prev_);
    G.noalias() = At.lazyProduct(At.transpose());
    // Full rank, well above the rank tolerance (G - t2 I positive definite, as the level's
    // fast path decides it): N -= (L^-1 A~)^T (L^-1 A~), G = L L^T.
    const double t2 = std::max(tol2, 64.0 * std::numeric_limits<double>::epsilon() * G.trace());
    if (choleskyAboveShift(G, U, t2)) {
      forwardSubstitute(U, At);
      N_prev_.noalias() -= At.transpose().lazyProduct(At);
      rank += m;
      continue;
    }
    (void)symmetricEigen(G, ev, U);
    const double zero2 = std::max(tol2, 64.0 * std::numeric_limits<double>::epsilon() * std::max(ev[m - 1], 0.0));
    for (int i = 0; i < m; ++i) {
      if (!(ev[i] > zero2)) continue;
      g_.noalias() = At.transpose().lazyProduct(U.col(i)) / std::sqrt(ev[i]);  // a unit row direction
      N_prev_.noalias() -= g_ * g_.transpose();
      ++rank;
    }
  }
  return n_ - rank;
}

void VelocitySolver::activeBoundsAt(const Eigen::VectorXd& x) {
  // The active bounds, each kept only if its row is independent of those kept before it in
  // the null space N = N_prev_ (an incremental Cholesky factor of G = C_W N C_W^T in Gw_, a
  // pivot above rounding): a dependent one moves with them along any step that keeps them, so
  // it cannot block one, and leaving it out keeps G well conditioned (the Cholesky paths).
  nfix_ = 0;
  Eigen::MatrixXd& L = Gw_;
  for (int i = 0; i < n_ + np_; ++i) {
    if (!boundCounts(i)) continue;
    const double v = boundValue(i, x), lo = boundLower(i), hi = boundUpper(i);
    const double tol = 1e-9 * std::max(1.0, std::abs(v));
    double c = 0.0;
    if (std::abs(v - hi) <= tol) c = hi;
    else if (std::abs(v - lo) <= tol) c = lo;
    else continue;
    const int w = nfix_;
    auto col = NW_.col(w);
    bounded::nullSpaceColumn(N_prev_, C_, n_, i, col);
    const double gii = boundValue(i, col);
    double d2 = gii;
    for (int j = 0; j < w; ++j) {  // row w of L: L(w, j) = (G(w, j) - sum_k L(w, k) L(j, k)) / L(j, j)
      double sj = boundValue(fix_[static_cast<std::size_t>(j)], col);
      for (int k = 0; k < j; ++k) sj -= L(w, k) * L(j, k);
      L(w, j) = sj / L(j, j);
      d2 -= L(w, j) * L(w, j);
    }
    if (!(d2 > 1e-10 * std::max(1.0, gii))) continue;  // dependent on those kept
    L(w, w) = std::sqrt(d2);
    fixBound(i, c);  // at w = nfix_
  }
}

bool VelocitySolver::activeSetLevel(Level& L, int m, int dof, bool first, bool last, SolveReport& out, int& taken) {
  const int nb = n_ + np_;
  for (int it = 0; it < 3 * nb + 3; ++it) {
    SolveReport trial;
    trial.sigma_min = 1e300;
    const int rank_w = saturate();  // x_ = x~, N_ = Nbar for W (x_prev_, N_prev_ where W is empty)
    want_beta_ = false;
    int rank = 0;
    if (dof - rank_w > 0) {
      rank = runLevel(L, m, dof - rank_w, first && nfix_ == 0, last, trial);  // x_ = x_W
    } else {
      // W leaves no freedom: x_W = x~, the level's residual there.
      L.r.head(m) = L.bhat.head(m);
      L.r.head(m).noalias() -= L.Ahat.topRows(m).lazyProduct(x_);
      if (L.r.head(m).cwiseAbs().maxCoeff() > opt_.residual_tolerance) {
        trial.level_not_achieved = true;
        trial.worst_level = L.priority;
      }
    }
    // The step from qp_x_ (feasible) to x_W: the first bound outside W that it crosses blocks
    // it (only a bound x_W violates can: the bounds are convex).
    double alpha = kInf, block_c = 0.0;
    int block = -1;
    for (int i = 0; i < nb; ++i) {
      if (!boundCounts(i) || saturated(i)) continue;
      double step = 0.0, c = 0.0;
      if (!bounded::blockingStep(boundValue(i, qp_x_), boundValue(i, x_), boundLower(i), boundUpper(i), step, c))
        continue;
      if (step < alpha) alpha = step, block = i, block_c = c;
    }
    if (block >= 0) {
      qp_x_ += alpha * (x_ - qp_x_);
      fixBound(block, block_c);
      continue;
    }
    qp_x_ = x_;
    const int drop = wrongSignMultiplier(L, m);
    if (drop < 0) {
      out = trial;
      out.level_not_achieved |= !saturatedInequalitiesHeld();
      taken = rank_w + rank;
      return true;
    }
    --nfix_;
    fix_[static_cast<std::size_t>(drop)] = fix_[static_cast<std::size_t>(nfix_)];
    c_[drop] = c_[nfix_];
  }
  return false;
}

int VelocitySolver::wrongSignMultiplier(const Level& L, int m) {
  const int w = nfix_;
  if (w == 0) return -1;
  // KKT of the level with W held, in the null space of the levels above: the gradient of
  // 1/2 ||A^ x - b^||^2 at x_W, g = -A^^T r, balances the bounds' rows, N g + M^T mu = 0 with
  // M = C_W N (N = N_{k-1}, the bounds' rows C_W: e_j^T for a joint, c_g for a row). So
  // h = N A^^T r = M^T mu and mu = (M M^T)^+ M h = G^+ C_W h, G = C_W N C_W^T (least squares:
  // exact where W's rows are independent in the null space; G's decomposition is saturate()'s
  // for this W). A bound held at its upper side
  // needs mu >= 0, at its lower side mu <= 0; the one that most violates this is released.
  g_.noalias() = L.Ahat.topRows(m).transpose().lazyProduct(L.r.head(m));
  dx_.noalias() = N_prev_.lazyProduct(g_);  // h
  // G^+ from the decomposition saturate() made of this W (the level solve since leaves it).
  auto d = dw_.head(w);
  for (int c = 0; c < w; ++c) d[c] = boundValue(fix_[static_cast<std::size_t>(c)], dx_);  // (C_W h)_c
  applySaturationInverse(w, d);
  const auto mu = d;
  const double tol = 1e-10 * (1.0 + dx_.norm());
  int drop = -1;
  double worst = -tol;
  for (int c = 0; c < w; ++c) {
    const int id = fix_[static_cast<std::size_t>(c)];
    const double lo = boundLower(id), hi = boundUpper(id);
    if (lo == hi) continue;  // an equality: never released
    const double signed_mu = c_[c] == hi ? mu[c] : -mu[c];
    if (signed_mu < worst) worst = signed_mu, drop = c;
  }
  return drop;
}

bool VelocitySolver::fullServiceExcluded(Level& L, int m, double s, bool box) {
  // Only a level SNS scaled (s in (0, 1): at s = 0 the active set is kept for a smaller
  // residual, in full or not), whose active set searches SNS's null space of the levels above
  // (none of them saturated, no seeds), knowing the level's residual without bounds.
  if (higher_saturated_ || nseed_ > 0 || m == 0 || !(free_res2_ >= 0.0) || !(s > 0.0 && s < 1.0)) return false;
  x1_ = best_a_;  // SNS's point at the best pass's scale (x1_ is free after the passes)
  x1_.noalias() += s * best_beta_;
  auto nu = L.coef.head(m), r0 = L.coef_b.head(m);  // free between level solves
  nu = L.bhat0.head(m);
  nu.noalias() -= L.Ahat.topRows(m).lazyProduct(x1_);
  r0 = L.bhat0.head(m);
  r0.noalias() -= L.Ahat.topRows(m).lazyProduct(x_prev_);
  const double nn = nu.norm(), tol = 1e-8 * (1.0 + L.bhat0.head(m).norm());  // tryActiveSet's tol
  if (!(nn > 0.0)) return false;
  g_.noalias() = L.Ahat.topRows(m).transpose().lazyProduct(nu);
  if (box) {
    if (!boxRowsNullSpace(g_, dx_)) return false;
  } else {
    dx_.noalias() = N_prev_.lazyProduct(g_);  // c = N A^^T nu: the levels above's null space
  }
  return bounded::residualLowerBound(nu.dot(r0), nn, dx_, x_prev_, xlo_, xhi_, n_) >
         std::sqrt(free_res2_) + 2.0 * tol;
}

bool VelocitySolver::scaleIsMaximal(const Level& L, int m) {
  // The level's task scale is an LP: max s over x in x_{k-1} + range(N), A^ x = s b^ (a level
  // of full row rank), the bounds. At the best pass's point x(s*) the bounds W' (the pass's
  // saturations and the critical bound) are active, and the pass that saturates all of W'
  // leaves the level one rank short: some nu0 has nu0^T A^ Nbar_W' = 0, the eigenvector of
  // the zero eigenvalue of A~ A~^T. Then h = N A^^T nu0 lies in range(M^T), M = C_W' N, and
  // M^T mu0 = -h has the solution mu0 = -G^+ C_W' h (G = M M^T, saturate()'s decomposition of
  // that pass, still in Uw_). The LP's KKT conditions at x(s*),
  //   N (sum_i lambda_i sigma_i c_i^T + A^^T nu) = 0,  b^^T nu = -1,  lambda >= 0
  // (sigma_i = +1 at an upper bound, -1 at a lower one), hold with nu = t nu0, lambda_i =
  // t mu0_i sigma_i, t = -1 / (b^^T nu0), if those lambda_i are >= 0: then s* is the largest
  // scale (an LP's KKT point is its optimum). Anything else (no single zero direction, a
  // multiplier of the wrong sign, rounding): not shown, false.
  const int w = nfix_;
  if (m == 0 || m > n_ || w == 0) return false;
  const auto ev = L.ev.head(m);
  if (!(ev[0] <= L.eig_zero2) || (m > 1 && !(ev[1] > L.eig_zero2))) return false;
  const auto nu0 = L.U.topLeftCorner(m, m).col(0);
  const double bn = L.bhat.head(m).dot(nu0);
  if (!(std::abs(bn) > 1e-9 * L.bhat.head(m).norm())) return false;
  g_.noalias() = L.Ahat.topRows(m).transpose().lazyProduct(nu0);
  dx_.noalias() = N_prev_.lazyProduct(g_);  // h
  auto d = dw_.head(w);
  auto mu = mu_.head(w);
  for (int c = 0; c < w; ++c) d[c] = boundValue(fix_[static_cast<std::size_t>(c)], dx_);
  applySaturationInverse(w, d);  // saturate()'s decomposition of that pass
  mu = -d;
  // The residual of M^T mu0 + h (into g_): zero to rounding, else nu0 was no null direction.
  g_ = dx_;
  for (int c = 0; c < w; ++c) {
    auto col = NW_.col(c);  // free: saturate() is done with it
    bounded::nullSpaceColumn(N_prev_, C_, n_, fix_[static_cast<std::size_t>(c)], col);
    g_.noalias() += mu[c] * col;
  }
  if (!(g_.norm() <= 1e-8 * (1.0 + dx_.norm()))) return false;
  const double scale = -1.0 / bn, tol = 1e-9 * std::abs(scale) * (1.0 + mu.cwiseAbs().maxCoeff());
  for (int c = 0; c < w; ++c) {
    const int id = fix_[static_cast<std::size_t>(c)];
    if (boundLower(id) == boundUpper(id)) continue;
    const double lambda = scale * mu[c] * (c_[c] == boundUpper(id) ? 1.0 : -1.0);
    if (lambda < -tol) return false;
  }
  return true;
}

}  // namespace itasc
