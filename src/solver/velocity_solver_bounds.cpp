// The bounded solve: hard joint-velocity bounds by Saturation in the Null Space (SNS; see
// velocity_solver.hpp for the algorithm and its reference). Everything here is in the scaled
// coordinates x = W_q^1/2 qdot, where a joint's box [lower, upper] stays a box.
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

bool VelocitySolver::saturated(int id) const {
  return std::find(fix_.begin(), fix_.begin() + nfix_, id) != fix_.begin() + nfix_;
}

bool VelocitySolver::allBoundsHeld(const Eigen::VectorXd& x) const {
  for (int i = 0; i < n_ + np_; ++i) {
    if (!boundCounts(i)) continue;
    const double v = boundValue(i, x), lo = boundLower(i), hi = boundUpper(i);
    if (v > hi + slack(hi) || v < lo - slack(lo)) return false;
  }
  return true;
}

bool VelocitySolver::withinBounds(const Eigen::VectorXd& x) const {
  for (int i = 0; i < n_; ++i)
    if (x[i] > xhi_[i] + slack(xhi_[i]) || x[i] < xlo_[i] - slack(xlo_[i])) return false;
  // Inequality rows: a saturated one is at its bound as far as the null space lets it be.
  for (int g = 0; g < np_; ++g) {
    if (!ion_[static_cast<std::size_t>(g)] || saturated(n_ + g)) continue;
    const double v = C_.row(g).dot(x);
    if (v > chi_[g] + slack(chi_[g]) || v < clo_[g] - slack(clo_[g])) return false;
  }
  return true;
}

int VelocitySolver::saturate() {
  x_ = x_prev_;
  N_ = N_prev_;
  n_modified_ = true;
  const int w = nfix_;
  if (w == 0) return 0;
  // NW = N(:, W), G = N(W, W) = NW(W, :) (N is a symmetric projector: M = N(W, :) has
  // M M^T = N(W, W) and M^+ = N(:, W) N(W, W)^+).
  auto NW = NW_.leftCols(w);
  auto G = Gw_.topLeftCorner(w, w);
  auto d = dw_.head(w);
  auto t = tw_.head(w);
  // A bound's row: e_j^T for a joint, c_g for an inequality (M = C_W N, M^+ = N C_W^T (C_W N C_W^T)^+).
  for (int c = 0; c < w; ++c) {
    const int j = fix_[static_cast<std::size_t>(c)];
    auto col = NW.col(c);
    bounded::nullSpaceColumn(N_prev_, C_, n_, j, col);
    d[c] = c_[c] - boundValue(j, x_prev_);
  }
  for (int r = 0; r < w; ++r) {
    const int j = fix_[static_cast<std::size_t>(r)];
    for (int c = 0; c < w; ++c) G(r, c) = j < n_ ? NW(j, c) : C_.row(j - n_).dot(NW.col(c));
  }
  // x~ = x + NW G^+ d; Nbar = N - K K^T with K K^T = NW G^+ NW^T.
  const int rank = decomposeSaturation(w);
  applySaturationInverse(w, d);
  x_.noalias() += NW.lazyProduct(d);
  auto K = NW;  // n x w view, overwritten in place row by row
  if (sat_chol_) {
    // K = NW L^-T (G = L L^T): each row k^T of K solves L k = (row of NW)^T.
    const auto F = Uw_.topLeftCorner(w, w);
    for (int r = 0; r < n_; ++r) {
      t = K.row(r).transpose();
      forwardSubstitute(F, t);
      K.row(r) = t.transpose();
    }
  } else {
    // K = NW U diag(ev^-1/2) over the eigenvalues kept.
    const auto U = Uw_.topLeftCorner(w, w);
    const auto ev = evw_.head(w);
    for (int r = 0; r < n_; ++r) {
      t = K.row(r).transpose();
      for (int i = 0; i < w; ++i) {
        double s = 0.0;
        for (int c = 0; c < w; ++c) s += t[c] * U(c, i);
        K(r, i) = ev[i] > sat_zero_ ? s / std::sqrt(ev[i]) : 0.0;
      }
    }
  }
  N_.noalias() -= K.lazyProduct(K.transpose());
  return rank;
}

int VelocitySolver::decomposeSaturation(int w) {
  // Cholesky where G - t I is positive definite, t = 1e-10 max(1, trace G): every eigenvalue
  // exceeds t >= the eigen path's zero threshold 1e-10 max(1, ev_max), so that path would drop
  // none and G^+ = G^-1: the same result to rounding, a fraction of the work.
  auto G = Gw_.topLeftCorner(w, w);
  auto F = Uw_.topLeftCorner(w, w);
  const double t = 1e-10 * std::max(1.0, G.trace());
  // Joints only below no level, or independent ones: G diagonal, its factor the square roots.
  bool diagonal = true;
  for (int c = 0; c < w && diagonal; ++c)
    for (int r = c + 1; r < w && diagonal; ++r) diagonal = G(r, c) == 0.0;
  if (diagonal && G.diagonal().minCoeff() > t) {
    F.setZero();
    F.diagonal() = G.diagonal().cwiseSqrt();
    sat_chol_ = true;
    return w;
  }
  sat_chol_ = choleskyAboveShift(G, F, t);
  if (sat_chol_) return w;
  // G^+ over the eigenvalues above rounding (a joint the levels above leave no freedom to has
  // N(j, j) = 0: it cannot be set, and its direction is dropped).
  auto ev = evw_.head(w);
  (void)symmetricEigen(G, ev, F);
  sat_zero_ = 1e-10 * std::max(1.0, ev[w - 1]);
  int rank = 0;
  for (int i = 0; i < w; ++i) rank += ev[i] > sat_zero_;
  return rank;
}

void VelocitySolver::applySaturationInverse(int w, Eigen::Ref<Eigen::VectorXd> d) {
  const auto F = Uw_.topLeftCorner(w, w);
  if (sat_chol_) {
    forwardSubstitute(F, d);
    backwardSubstitute(F, d);
    return;
  }
  const auto ev = evw_.head(w);
  auto t = tw_.head(w);
  t.noalias() = F.transpose().lazyProduct(d);
  for (int i = 0; i < w; ++i) t[i] = ev[i] > sat_zero_ ? t[i] / ev[i] : 0.0;
  d.noalias() = F.lazyProduct(t);
}

int VelocitySolver::addViolatedSeeds(const Eigen::VectorXd& x) {
  int added = 0;
  for (int g = 0; g < np_; ++g) {
    if (!ion_[static_cast<std::size_t>(g)]) continue;
    const double v = C_.row(g).dot(x);
    if (v <= chi_[g] + slack(chi_[g]) && v >= clo_[g] - slack(clo_[g])) continue;
    if (std::find(seed_.begin(), seed_.begin() + nseed_, n_ + g) != seed_.begin() + nseed_) continue;
    seed_[static_cast<std::size_t>(nseed_)] = n_ + g;
    seed_c_[nseed_] = v > chi_[g] ? chi_[g] : clo_[g];
    ++nseed_;
    ++added;
  }
  return added;
}

int VelocitySolver::solveLevelBounded(Level& L, int m, int dof, bool first, bool last, SolveReport& rep) {
  if (m > 0) L.bhat0.head(m) = L.bhat.head(m);  // SNS scales bhat in place; the active set needs it whole
  free_res2_ = -1.0;
  SolveReport lr = rep;
  int taken = 0;
  if (np_ == 0) {
    nseed_ = 0;
    taken = attemptLevel(L, m, dof, first, last, lr);
  } else {
    // With inequality rows: where the greedy saturation leaves a row violated, the level is
    // tried again with the rows it violated saturated first, at the bound each violated (at
    // most kAttempts tries; an active-set step that only adds). Saturating the rows the state
    // before the level violates first, from the start, held fewer of them in the reference test.
    constexpr int kAttempts = 3;
    x_prev_ = x_;
    N_prev_ = N_;
    nseed_ = 0;
    for (int attempt = 1;; ++attempt) {
      lr = rep;
      if (m > 0) L.bhat.head(m) = L.bhat0.head(m);  // an attempt's scale or stand-still changed it
      taken = attemptLevel(L, m, dof, first, last, lr);
      if (attempt == kAttempts || addViolatedSeeds(x_) == 0) break;
      x_ = x_prev_;
      N_ = N_prev_;
    }
  }
  // SNS scaled the level or left a bound violated: the active-set level where it does better.
  if (opt_.active_set && needsActiveSet(L, m) && tryActiveSet(L, m, dof, first, last, rep, taken)) return taken;
  rep = lr;
  return taken;
}

int VelocitySolver::attemptLevel(Level& L, int m, int dof, bool first, bool last, SolveReport& rep) {
  // The state before the level. N is saved lazily: the last level's solve leaves it as it is.
  x_prev_ = x_;
  if (!last) N_prev_ = N_;
  nfix_ = 0;
  scale_maximal_ = false;
  full_excluded_ = false;
  int best_nfix = -1, rank0 = -1, best_taken = 0;
  double best_s = -1.0;
  SolveReport best_trial;
  for (; nfix_ < nseed_; ++nfix_) {
    fix_[static_cast<std::size_t>(nfix_)] = seed_[static_cast<std::size_t>(nfix_)];
    c_[nfix_] = seed_c_[nfix_];
  }
  if (nfix_ > 0 && last) N_prev_ = N_;
  const bool must = nseed_ > 0 || (np_ > 0 && !withinBounds(x_prev_));
  // A level of inequality rows only (m = 0) is saturation alone: x(1) = x(0).
  auto level = [&](bool fst, int d, SolveReport& r) { return m > 0 ? runLevel(L, m, d, fst, last, r) : 0; };
  for (int pass = 0; pass <= n_ + np_; ++pass) {
    // x(1): the level at full target with the saturated set W of this pass.
    SolveReport trial;
    trial.sigma_min = 1e300;
    const int rank_w = pass == 0 && nfix_ == 0 ? 0 : saturate();  // x_ and N_ are the state before
    want_beta_ = true;
    const int rank = level(first && nfix_ == 0, dof - rank_w, trial);
    want_beta_ = false;

    if (rank0 < 0) rank0 = rank;
    if (pass == 0 && nfix_ == 0 && m > 0) free_res2_ = L.r.head(m).squaredNorm();  // the level without bounds
    // This saturation costs the level rank: take the best found. Where the state before the
    // level violates an inequality row (the levels above left it there, or its output is out
    // of bounds) and no scale has fitted yet, saturate on at the lower rank: the bounds come
    // before the level's equalities, and standing still would keep the violation.
    if (rank < rank0 && (best_nfix >= 0 || !must)) {
      full_excluded_ = opt_.active_set && opt_.dual_bound && best_nfix >= 0 && fullServiceExcluded(L, m, best_s, false);
      // The certificate only for a scale in (0, 1): at s = 0 the active set's result is kept
      // where its residual is smaller, a largest scale of zero or not.
      scale_maximal_ = opt_.active_set && !full_excluded_ && best_nfix >= 0 && best_s > 0.0 && best_nfix + 1 == nfix_ &&
                       rank0 == m && rank + 1 == m && scaleIsMaximal(L, m);
      break;
    }
    rank0 = std::min(rank0, rank);
    if (withinBounds(x_)) {   // fits: the level is served in full
      trial.level_not_achieved |= !saturatedInequalitiesHeld();
      // withinBounds checked every bound but the saturated ones: without saturations, held.
      level_scale_ = 1.0;
      level_fit_ = true;
      level_held_ = nfix_ == 0 || !opt_.active_set || allBoundsHeld(x_);
      merge(trial, L.priority, rep);
      countSaturated(rep);
      return rank_w + rank;
    }
    // The last level's solve leaves N as it was: N_prev_ from it. (With seeds, N is their
    // Nbar: the later passes then keep the seeds' rows where x_{k-1} has them rather than at
    // their bounds. Saving N_prev_ before the seeds instead, which saturates them at their
    // bounds in every pass, was measured and not kept: docs/design.md 11e. The active set
    // recomputes its null space there.)
    if (pass == 0 && last) N_prev_ = N_;
    // x(0) = a, the same level with a zero target. The level's solve is linear in its target
    // (x(s) = x~ + A~^#(lambda) (s b^ - A^ x~), the damping set by A~ alone), so a = x(1) - beta
    // with beta = A~^#(lambda) b^, which the solve computed beside x(1).
    x1_ = x_;
    if (m == 0) {
      // no target: a = x(1)
    } else if (first && nfix_ == 0) {
      x_.setZero();  // the first level from x = 0 with a zero target: a = 0
    } else {
      x_ -= levelBeta(L, m);
    }
    // The largest s in [0, 1] with a + s beta in the bounds over the joints that are free,
    // and the joint that limits it (critical), with the bound it crosses.
    double s_lo = 0.0, s_hi = 1.0, crit_s = kInf, crit_c = 0.0;
    int crit = -1;
    for (int i = 0; i < n_ + np_; ++i) {
      if (!boundCounts(i) || saturated(i)) continue;
      // Exact bounds; a joint on its bound to rounding (one the levels above saturated) reads
      // as on it, not beyond.
      const double a = boundValue(i, x_), beta = boundValue(i, x1_) - a, lo = boundLower(i), hi = boundUpper(i);
      bounded::ScaleInterval v = bounded::scaleInterval(a, beta, lo, hi);  // feasible s: [dn, up]
      s_hi = std::min(s_hi, v.up);
      s_lo = std::max(s_lo, v.dn);
      // An inequality row violated at s = 0 that no s in [0, 1] brings back: the most critical,
      // saturated at the bound it violates.
      double key = v.up;
      if (i >= n_ && (!v.below_hi || !v.above_lo) && (v.dn > 1.0 || v.up < 0.0))
        key = -kInf, v.cross = v.below_hi ? lo : hi;
      if (key < 1.0 && key < crit_s) crit_s = key, crit = i, crit_c = v.cross;
    }
    if (s_lo <= s_hi && s_hi > best_s) {
      // The best pass so far: its saturated set, its a and beta, and the projector its level
      // left (x(s) = a + s beta is the level solved at s b^ with the same A~ and damping).
      best_s = s_hi;
      best_nfix = nfix_;
      best_taken = rank_w + rank;
      best_trial = trial;
      best_a_ = x_;
      best_beta_ = x1_ - x_;
      if (!last) best_N_ = N_;
    }
    if (crit < 0) break;  // violated only through W (rounding): nothing left to saturate
    fixBound(crit, crit_c);
  }
  // The best saturated set and scale found (s < 1). If no scale fits (a level below the first
  // whose zero target would undo, against the bounds, what the levels above did), the level
  // stands still: x stays x_{k-1} (inside the bounds), it is reported at scale 0, and the
  // levels below keep to its null space all the same.
  // The saturated set only grew over the passes: the best one is a prefix of fix_.
  const bool feasible = best_nfix >= 0;
  const double s = feasible ? std::max(best_s, 0.0) : 0.0;
  nfix_ = feasible ? best_nfix : 0;
  SolveReport fin;
  int taken = 0;
  if (feasible) {
    // The best pass at scale s: x = a + s beta, its projector, its level's report (damping,
    // sigma_min: the same A~); achieved as far as its residual at s b^ says.
    x_ = best_a_;
    x_.noalias() += s * best_beta_;
    if (!last) N_ = best_N_;
    fin = best_trial;
    fin.level_not_achieved = false;
    if (m > 0) {
      L.bhat.head(m) *= s;
      L.r.head(m) = L.bhat.head(m);
      L.r.head(m).noalias() -= L.Ahat.topRows(m).lazyProduct(x_);
      fin.level_not_achieved = L.r.head(m).cwiseAbs().maxCoeff() > opt_.residual_tolerance;
    }
    taken = best_taken;
  } else {
    const int rank_w = saturate();
    L.bhat.head(m).noalias() = L.Ahat.topRows(m).lazyProduct(x_prev_);  // a zero residual: no step
    fin.sigma_min = 1e300;
    taken = rank_w + level(first && nfix_ == 0, dof - rank_w, fin);
  }
  if (m == 0) {
    // inequality rows only: they could not all be held (the level stands still)
    fin.level_not_achieved = !feasible;
  } else if (s < 1.0) {
    fin.level_not_achieved = true;  // served at s b^, not b^
    rep.scaled = true;
    rep.scale = std::min(rep.scale, s);
    if (rep.scaled_level == 0) rep.scaled_level = L.priority;
  }
  fin.level_not_achieved |= !saturatedInequalitiesHeld();
  level_scale_ = s;
  level_fit_ = false;
  level_held_ = !opt_.active_set || allBoundsHeld(x_);  // read by the active set only
  rep.active_set_excluded += activeSetExcluded();  // needsActiveSet will say no
  merge(fin, L.priority, rep);
  countSaturated(rep);
  return taken;
}

void VelocitySolver::countSaturated(SolveReport& rep) const {
  for (int c = 0; c < nfix_; ++c) (fix_[static_cast<std::size_t>(c)] < n_ ? rep.saturated : rep.inequalities_active) += 1;
}

bool VelocitySolver::saturatedInequalitiesHeld() const {
  // A saturation the null space cannot carry leaves its row short of the bound.
  for (int c = 0; c < nfix_; ++c) {
    const int id = fix_[static_cast<std::size_t>(c)];
    if (id < n_) continue;
    const double v = boundValue(id, x_);
    if (v > boundUpper(id) + 1e-9 * std::max(1.0, std::abs(v)) || v < boundLower(id) - 1e-9 * std::max(1.0, std::abs(v)))
      return false;
  }
  return true;
}

SolveReport VelocitySolver::solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active,
                                  const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, Eigen::VectorXd& qdot) {
  return solveBounded(A, b, active, lower, upper, nullptr, nullptr, qdot);
}

SolveReport VelocitySolver::solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active,
                                  const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                                  const Eigen::VectorXd& row_lower, const Eigen::VectorXd& row_upper,
                                  Eigen::VectorXd& qdot) {
  return solveBounded(A, b, active, lower, upper, &row_lower, &row_upper, qdot);
}

void VelocitySolver::solveGeneral(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active,
                                  SolveReport& rep) {
  x_.setZero();
  if (levels_.size() > 1 || n_modified_) N_.setZero(), N_.diagonal().setOnes();  // I; one level: stays I unless saturated
  n_modified_ = false;
  int dof = n_;
  bool first = true;
  higher_saturated_ = false;
  for (std::size_t k = 0; k < levels_.size(); ++k) {
    Level& L = levels_[k];
    const int m = packLevel(L, A, b, active);
    L.packed = m;
    const int g0 = k == 0 ? 0 : ineq_end_[k - 1];
    np_ = ineq_end_[k];
    bool own = false;  // the level has inequality rows of its own that count
    for (int g = g0; g < np_; ++g) own = own || ion_[static_cast<std::size_t>(g)];
    if (m == 0 && !own) continue;
    const bool last = k + 1 == levels_.size();
    level_index_ = static_cast<int>(k);
    const int taken = solveLevelBounded(L, m, dof, first, last, rep);
    higher_saturated_ = higher_saturated_ || nfix_ > 0;
    first = false;
    if (!last) dof -= taken;
  }
}

SolveReport VelocitySolver::solveBounded(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active,
                                         const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                                         const Eigen::VectorXd* row_lower, const Eigen::VectorXd* row_upper,
                                         Eigen::VectorXd& qdot) {
  SolveReport rep;
  rep.sigma_min = 1e300;
  bool ok = A.rows() == rows_ && A.cols() == n_ && b.size() == rows_ && qdot.size() == n_ && lower.size() == n_ &&
            upper.size() == n_ && A.allFinite();
  // b is read for the equality rows only (an inequality row's entry may be anything).
  for (int k = 0; ok && k < numLevels(); ++k)
    for (int r : levels_[static_cast<std::size_t>(k)].rows) ok = ok && std::isfinite(b[r]);
  if (row_lower && (row_lower->size() != rows_ || !row_upper || row_upper->size() != rows_)) ok = false;
  for (std::size_t g = 0; ok && g < ineq_row_.size(); ++g) {
    const int row = ineq_row_[g];
    const Eigen::Index gi = static_cast<Eigen::Index>(g);
    ion_[g] = 0;
    if (!row_lower || (active && !active[row])) continue;
    const double lo = (*row_lower)[row], hi = (*row_upper)[row];
    ok = lo <= hi && lo < kInf && hi > -kInf;  // false for NaN too
    if (!ok || (lo == -kInf && hi == kInf)) continue;
    ion_[g] = 1;
    clo_[gi] = lo;
    chi_[gi] = hi;
    C_.row(gi) = A.row(row).cwiseProduct(inv_sqrt_wq_.transpose());
  }
  for (int i = 0; ok && i < n_; ++i) {
    const double lo = std::max(lower[i], -vmax_[i]), hi = std::min(upper[i], vmax_[i]);
    ok = lo <= hi;  // false for NaN too
    xlo_[i] = lo * sqrt_wq_[i];
    xhi_[i] = hi * sqrt_wq_[i];
  }
  if (!ok) {
    if (qdot.size() == n_) qdot.setZero();
    rep.status = SolverStatus::Failed;
    return rep;
  }
  // No inequality row counts: the box path, where it takes the problem (velocity_solver_box.cpp).
  bool box = opt_.box_path && opt_.cholesky_fast_path;
  for (std::size_t g = 0; box && g < ion_.size(); ++g) box = ion_[g] == 0;
  if (!(box && solveBox(A, b, active, rep))) solveGeneral(A, b, active, rep);
  // Rounding, or a saturation the null space could not carry: clip, and say so if it mattered
  // (without a saturation or a scale, every level passed withinBounds: x is in the box to
  // rounding, and is left as the unbounded solve computed it).
  for (int i = 0; (rep.saturated > 0 || rep.inequalities_active > 0 || rep.scaled) && i < n_; ++i) {
    const double c = std::clamp(x_[i], xlo_[i], xhi_[i]);
    if (std::abs(c - x_[i]) > slack(c)) rep.clipped = true;
    x_[i] = c;
  }
  // The inequality rows at a bound (saturated, or reached by a task scale).
  rep.inequalities_active = 0;
  for (std::size_t g = 0; g < ineq_row_.size(); ++g) {
    if (!ion_[g]) continue;
    const Eigen::Index gi = static_cast<Eigen::Index>(g);
    const double v = C_.row(gi).dot(x_), tol = 1e-9 * std::max(1.0, std::abs(v));
    rep.inequalities_active += v >= chi_[gi] - tol || v <= clo_[gi] + tol;
  }
  qdot = inv_sqrt_wq_.cwiseProduct(x_);
  if (!qdot.allFinite()) {
    qdot.setZero();
    rep.status = SolverStatus::Failed;
    return rep;
  }
  if (rep.sigma_min == 1e300) rep.sigma_min = 0.0;
  rep.status = (rep.damped || rep.scaled || rep.level_not_achieved || rep.clipped) ? SolverStatus::Degraded
                                                                                   : SolverStatus::Ok;
  return rep;
}

}  // namespace itasc
