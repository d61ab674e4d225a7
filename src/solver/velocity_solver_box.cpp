// The bounded solve's box path (SolverOptions::box_path; docs/design.md 11f; its face and
// damped solve: velocity_solver_box_face.cpp, its small kernels: box_kernels.hpp): where no
// inequality row counts, every bound is a joint's, and saturating a joint removes its column.
// Everything is in the scaled coordinates x = W_q^1/2 qdot. With U the rows of the levels above
// (their images held: U x = U x_{k-1}), A^ the level's m rows, W the fixed joints of a pass
// (saturated, or held by a level above) and F the free ones, SNS's pass and the active set's
// iterate are one face (boxFace):
//
//   x = x_{k-1} + d,   d_W = c_W - x_{k-1,W},   d_F the minimum-norm step with
//   U_F d_F = -U_W d_W   and   A^_F d_F = b^ - A^ x_{k-1} - A^_W d_W
//   (the last in least squares where F leaves fewer than m directions in null(U_F)).
//
// That is the general path's x~ + A~^#(b^ - A^ x~) (velocity_solver.hpp): Nbar is the
// projector onto null(U) with x_W = 0, and x~'s move is orthogonal to range(Nbar), so the sum
// of the two minimum-norm steps is the minimum-norm step. Where (U_F; A^_F) = S_F has full row
// rank, d_F = S_F^T (S_F S_F^T)^-1 (u; r), by one Cholesky factor of the (p + m)-square stacked
// Gram matrix: its trailing block after the p rows above is the Schur complement
// A^_F P_F A^_F^T = A~ A~^T of the general path, and its shifted Cholesky (A~ A~^T - t^2 I
// positive definite) is the same undamped, full-rank test as the general fast path's. Else the
// level's damped least squares in null(U_F) with the general eigen path's rank and damping
// rules (boxDampedSolve). A row above that depends on the others on F (a level above left rank
// short) gets a zero column in the factor, as the general projector keeps its rank directions
// only; it must then be held by the others (a saturation the null space can carry).
//
// Around the faces the algorithm is the general path's, step for step and with the same tests
// and tolerances (attemptLevel, needsActiveSet, tryActiveSet, activeSetLevel, activeBoundsAt,
// wrongSignMultiplier); only the primitives change:
//   * the joints a level above saturated are held (bx_hold_) in the SNS passes below; in the
//     active set they are bounds like the others (the rows-only null space);
//   * a bound's multiplier: mu = N(W, W)^-1 (N A^^T r)_W, N = I - K^T K from the rows above;
//   * an active bound's independence: N_W(i, i) = 1 - u_i^T (U_F U_F^T)^-1 u_i;
//   * the LP certificate at SNS's rank stop from the Schur complement's null direction;
//   * the dual bound there (fullServiceExcluded, shared) with the projector onto null(U) on
//     every joint from the rows above's factor (boxRowsNullSpace).
// Where a level's unbounded solve holds the box, it is the general path's level solve (bit for
// bit the unbounded solve where no bound is reached); the first level that leaves the box
// starts from it. The path declines (false: the general path solves the problem from the
// start) where a row above is neither clearly dependent nor clearly independent on F (kPivot,
// kDependent), where a dependent row is not held, where N(W, W) is not positive definite above
// rounding (the general path's eigen pseudoinverse), and where the certificate needs that.
// Nothing allocates; every loop is bounded as in the general path.
#include <algorithm>
#include <cmath>
#include <limits>

#include "itasc/solver/cholesky.hpp"
#include "itasc/solver/symmetric_eigen.hpp"
#include "itasc/solver/velocity_solver.hpp"
#include "bounded_common.hpp"
#include "box_kernels.hpp"

namespace itasc {

using bounded::kInf;
using bounded::merge;
using box::nullDirection3;
using box::smallEigenvalues;

bool VelocitySolver::boxSnsLevel(Level& L, int m, bool first, SolveReport& rep, const SolveReport* seed,
                                 int seed_rank) {
  // attemptLevel without inequality rows (no seeds), by faces. `seed`: pass 0 is already solved
  // (by the general path's level solve, solveBox): x(1) in bx_seed_x_, beta_, bx_r_.
  x_prev_ = x_;
  nfix_ = 0;
  scale_maximal_ = false;
  full_excluded_ = false;
  int best_nfix = -1, rank0 = -1;
  double best_s = -1.0;
  bool unknown = false;  // a rank stop whose LP certificate the box path could not decide
  SolveReport best_trial, trial0;
  const Eigen::VectorXd& target = L.bhat0;
  for (int pass = 0; pass <= n_; ++pass) {
    boxFix(true);
    SolveReport trial;
    trial.sigma_min = 1e300;
    int rank = 0;
    if (pass == 0 && seed) {
      trial = *seed;
      rank = seed_rank;
      x_ = bx_seed_x_;
    } else {
      rank = boxFace(L, m, target, rank0 < 0 ? 0 : rank0, true, trial);
    }
    if (rank == kBoxBail) return false;
    if (rank0 < 0) rank0 = rank, trial0 = trial;
    if (pass == 0) free_res2_ = bx_r_.head(m).squaredNorm();  // the level without bounds
    if (rank < rank0) {  // this saturation costs the level rank: the best found stands
      full_excluded_ = opt_.active_set && opt_.dual_bound && best_nfix >= 0 && fullServiceExcluded(L, m, best_s, true);
      if (opt_.active_set && !full_excluded_ && best_nfix >= 0 && best_s > 0.0 && best_nfix + 1 == nfix_ &&
          rank0 == m && rank + 1 == m) {  // (a scale in (0, 1): attemptLevel's note)
        const int cert = boxScaleIsMaximal(L, m);
        scale_maximal_ = cert == 1;
        unknown = cert < 0;
      }
      break;
    }
    if (withinBounds(x_)) {  // fits: the level is served in full
      level_scale_ = 1.0;
      level_fit_ = true;
      level_held_ = nfix_ == 0 || !opt_.active_set || allBoundsHeld(x_);
      L.r.head(m) = bx_r_.head(m);  // the level's residual, as needsActiveSet reads it
      merge(trial, L.priority, rep);
      countSaturated(rep);
      return true;
    }
    // a = x(0) = x(1) - beta; the largest s with a + s beta in the box, and the critical joint.
    x1_ = x_;
    if (first && nfix_ == 0)
      x_.setZero();
    else
      x_ -= beta_;
    double s_lo = 0.0, s_hi = 1.0, crit_s = kInf, crit_c = 0.0;
    int crit = -1;
    for (int i = 0; i < n_; ++i) {
      if (bx_fixed_[static_cast<std::size_t>(i)] && !bx_hold_[static_cast<std::size_t>(i)]) continue;  // in W
      const bounded::ScaleInterval v = bounded::scaleInterval(x_[i], x1_[i] - x_[i], xlo_[i], xhi_[i]);
      s_hi = std::min(s_hi, v.up);
      s_lo = std::max(s_lo, v.dn);
      if (v.up < 1.0 && v.up < crit_s) crit_s = v.up, crit = i, crit_c = v.cross;
    }
    if (s_lo <= s_hi && s_hi > best_s) {
      best_s = s_hi;
      best_nfix = nfix_;
      best_trial = trial;
      best_a_ = x_;
      best_beta_ = x1_ - x_;
    }
    if (crit < 0) break;
    fixBound(crit, crit_c);
  }
  const bool feasible = best_nfix >= 0;
  const double s = feasible ? std::max(best_s, 0.0) : 0.0;
  nfix_ = feasible ? best_nfix : 0;
  SolveReport fin;
  if (feasible) {
    x_ = best_a_;
    x_.noalias() += s * best_beta_;
    fin = best_trial;
    auto r = bx_r_.head(m);
    r = s * target.head(m);
    r.noalias() -= L.Ahat.topRows(m).lazyProduct(x_);
    fin.level_not_achieved = r.cwiseAbs().maxCoeff() > opt_.residual_tolerance;
  } else {
    // No scale fits: the level stands still (the report of its solve at a zero residual).
    x_ = x_prev_;
    fin = trial0;
    fin.level_not_achieved = false;
    fin.worst_level = 0;
  }
  if (s < 1.0) {
    fin.level_not_achieved = true;
    rep.scaled = true;
    rep.scale = std::min(rep.scale, s);
    if (rep.scaled_level == 0) rep.scaled_level = L.priority;
  }
  level_scale_ = s;
  level_fit_ = false;
  level_held_ = !opt_.active_set || allBoundsHeld(x_);
  rep.active_set_excluded += activeSetExcluded();  // needsActiveSet will say no
  merge(fin, L.priority, rep);
  countSaturated(rep);
  // Where the certificate could not be decided here, the general path's may skip the active set.
  return !(unknown && !higher_saturated_);
}

int VelocitySolver::boxScaleIsMaximal(Level& L, int m) {
  // scaleIsMaximal (velocity_solver_active_set.cpp) at SNS's rank stop: W' = fix_ (the best
  // pass's saturations and its critical bound), whose pass leaves the level one rank short. Its
  // Schur complement A~ A~^T (boxFace left it in the trailing block of bx_G_) has the zero
  // eigenvector nu0; h = N A^^T nu0 with N the projector onto null(U) with the held joints
  // fixed (N = I - K0^T K0 on the joints not held), mu0 = -N(W', W')^-1 h_W', and the LP's
  // multipliers lambda_i = -mu0_i sigma_i / (b^^T nu0) must be >= 0. 1: shown maximal, 0: not
  // shown, -1: the general path's eigen pseudoinverse of N(W', W') would decide it (not here).
  const int p = bx_p_, w = nfix_, q = p + m;
  if (w == 0 || m > n_) return 0;
  auto Sig = bx_M_.topLeftCorner(m, m);
  const auto Gs = bx_G_.topLeftCorner(q, q).bottomRightCorner(m, m);
  Sig = Gs.selfadjointView<Eigen::Lower>();
  auto ev = bx_ev_.head(m);
  auto V = bx_V_.topLeftCorner(m, m);
  if (m <= 3) {
    // Closed form: the eigenvalues, then the smallest one's direction (a null vector of M -
    // ev0 I: the largest cross product of two columns for 3 x 3) and its Rayleigh quotient,
    // accurate to rounding in M as Jacobi's eigenvalue is.
    smallEigenvalues(Sig, m, ev);
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    if (m == 1) {
      v[0] = 1.0;
    } else if (m == 2) {
      const double a = Sig(0, 0) - ev[0], c = Sig(1, 1) - ev[0], b = Sig(1, 0);
      v.head<2>() = std::abs(a) >= std::abs(c) ? Eigen::Vector2d(-b, a) : Eigen::Vector2d(c, -b);
    } else {
      Eigen::Matrix3d S3 = Sig;
      S3.diagonal().array() -= ev[0];
      v = nullDirection3(S3);
    }
    if (!(v.squaredNorm() > 0.0)) return 0;
    v.normalize();
    V.col(0) = v.head(m);
    double rq = 0.0;
    for (int a = 0; a < m; ++a)
      for (int b = 0; b < m; ++b) rq += v[a] * Sig(a, b) * v[b];
    ev[0] = rq;
  } else {
    (void)symmetricEigen(Sig, ev, V);
  }
  const double zero2 = std::max(opt_.rank_tolerance * opt_.rank_tolerance,
                                64.0 * std::numeric_limits<double>::epsilon() * std::max(ev[m - 1], 0.0));
  if (!(ev[0] <= zero2) || (m > 1 && !(ev[1] > zero2))) return 0;
  const auto nu0 = V.col(0);
  const double bn = L.bhat0.head(m).dot(nu0);
  if (!(std::abs(bn) > 1e-9 * L.bhat0.head(m).norm())) return 0;
  // K0 = L^+ U on the joints not held (zero columns for the held ones).
  for (int j = 0; j < n_; ++j) bx_fixed_[static_cast<std::size_t>(j)] = bx_hold_[static_cast<std::size_t>(j)];
  if (!boxUpperFactor()) return -1;
  auto K = bx_K_.topLeftCorner(p, n_);
  for (int j = 0; j < n_; ++j) {
    if (bx_hold_[static_cast<std::size_t>(j)]) K.col(j).setZero();
    else K.col(j) = bx_S_.col(j).head(p);
  }
  forwardSubstitute(bx_LU_.topLeftCorner(p, p), K);
  Eigen::VectorXd& h = bx_d_;
  h.noalias() = bx_S_.middleRows(p, m).transpose().lazyProduct(nu0);
  for (int j = 0; j < n_; ++j)
    if (bx_hold_[static_cast<std::size_t>(j)]) h[j] = 0.0;
  auto t = bx_yb_.head(p);
  t.noalias() = K.lazyProduct(h);
  h.noalias() -= K.transpose().lazyProduct(t);
  auto G = Gw_.topLeftCorner(w, w);
  auto mu = mu_.head(w);
  for (int a = 0; a < w; ++a) {
    const int ja = fix_[static_cast<std::size_t>(a)];
    mu[a] = -h[ja];
    for (int b = 0; b <= a; ++b) {
      const int jb = fix_[static_cast<std::size_t>(b)];
      G(a, b) = (ja == jb ? 1.0 : 0.0) - K.col(ja).dot(K.col(jb));
    }
  }
  auto F = Uw_.topLeftCorner(w, w);
  if (!choleskyAboveShift(G, F, 1e-10 * std::max(1.0, G.trace()))) return -1;
  forwardSubstitute(F, mu);
  backwardSubstitute(F, mu);
  // The residual of h + N E_W'^T mu0: zero to rounding, else nu0 was no null direction.
  auto g = bx_t_.head(n_);
  g = h;
  for (int c = 0; c < w; ++c) {
    const int j = fix_[static_cast<std::size_t>(c)];
    g[j] += mu[c];
    t.noalias() = mu[c] * K.col(j);
    g.noalias() -= K.transpose().lazyProduct(t);
  }
  if (!(g.norm() <= 1e-8 * (1.0 + h.norm()))) return 0;
  const double scale = -1.0 / bn, tol = 1e-9 * std::abs(scale) * (1.0 + mu.cwiseAbs().maxCoeff());
  for (int c = 0; c < w; ++c) {
    const int id = fix_[static_cast<std::size_t>(c)];
    if (xlo_[id] == xhi_[id]) continue;
    const double lambda = scale * mu[c] * (c_[c] == xhi_[id] ? 1.0 : -1.0);
    if (lambda < -tol) return 0;
  }
  return 1;
}

bool VelocitySolver::boxRowsNullSpace(const Eigen::VectorXd& g, Eigen::VectorXd& c) {
  // c = N g, N = I - K^T K the projector onto null(U) of the rows above on every joint, K =
  // L^+ U (the rows-only null space, which is SNS's where no joint is held).
  const int p = bx_p_;
  c = g;
  if (p == 0) return true;
  std::fill(bx_fixed_.begin(), bx_fixed_.end(), std::uint8_t{0});
  if (!boxUpperFactor()) return false;
  auto K = bx_K_.topLeftCorner(p, n_);
  K = bx_S_.topRows(p);
  forwardSubstitute(bx_LU_.topLeftCorner(p, p), K);
  auto t = bx_yb_.head(p);
  t.noalias() = K.lazyProduct(g);
  c.noalias() -= K.transpose().lazyProduct(t);
  return true;
}

bool VelocitySolver::boxActiveBoundsAt(const Eigen::VectorXd& x) {
  // activeBoundsAt: the joints at a bound, each kept where it is independent of those kept
  // before it and of the rows above (N_W(i, i) > 1e-10 max(1, N(i, i))).
  const int p = bx_p_;
  nfix_ = 0;
  std::fill(bx_fixed_.begin(), bx_fixed_.end(), std::uint8_t{0});
  if (p > 0) {
    bx_LA_.topLeftCorner(p, p) = bx_LU_.topLeftCorner(p, p);  // U U^T, every joint free
    auto K = bx_K_.topLeftCorner(p, n_);  // K = L^+ U: N = I - K^T K
    K = bx_S_.topRows(p);
    forwardSubstitute(bx_LA_.topLeftCorner(p, p), K);
  }
  auto u = bx_u_.head(p);
  for (int i = 0; i < n_; ++i) {
    const double v = x[i], lo = xlo_[i], hi = xhi_[i], tol = 1e-9 * std::max(1.0, std::abs(v));
    double c = 0.0;
    if (std::abs(v - hi) <= tol) c = hi;
    else if (std::abs(v - lo) <= tol) c = lo;
    else continue;
    if (p > 0) {
      const double gii = 1.0 - bx_K_.col(i).head(p).squaredNorm();
      u = bx_S_.col(i).head(p);
      forwardSubstitute(bx_LU_.topLeftCorner(p, p), u);
      if (!(1.0 - u.squaredNorm() > 1e-10 * std::max(1.0, gii))) continue;  // dependent on those kept
    }
    fixBound(i, c);
    bx_fixed_[static_cast<std::size_t>(i)] = 1;
    if (p > 0 && !boxUpperFactor()) return false;  // kept by the general path's 1e-10, near rounding here
  }
  return true;
}

int VelocitySolver::boxWrongSignMultiplier(int m) {
  // wrongSignMultiplier: h = N A^^T r with N = I - K^T K the projector onto null(U) (K =
  // L_UU^+ U, every joint), mu = N(W, W)^-1 h_W, the general path's formula (its least squares
  // where the face's solve was damped, too).
  const int w = nfix_, p = bx_p_;
  if (w == 0) return -1;
  Eigen::VectorXd& g = bx_d_;
  g.noalias() = bx_S_.middleRows(p, m).transpose().lazyProduct(bx_r_.head(m));
  auto G = Gw_.topLeftCorner(w, w);
  auto mu = dw_.head(w);
  if (p > 0) {
    const auto K = bx_K_.topLeftCorner(p, n_);  // boxActiveBoundsAt's
    auto t = bx_yb_.head(p);
    t.noalias() = K.lazyProduct(g);
    g.noalias() -= K.transpose().lazyProduct(t);  // h
    for (int a = 0; a < w; ++a) {
      const int ja = fix_[static_cast<std::size_t>(a)];
      for (int b = 0; b <= a; ++b) {
        const int jb = fix_[static_cast<std::size_t>(b)];
        G(a, b) = (ja == jb ? 1.0 : 0.0) - K.col(ja).dot(K.col(jb));
      }
    }
  } else {
    G.setIdentity();
  }
  for (int c = 0; c < w; ++c) mu[c] = g[fix_[static_cast<std::size_t>(c)]];
  auto F = Uw_.topLeftCorner(w, w);
  if (!choleskyAboveShift(G, F, 1e-10 * std::max(1.0, G.trace()))) return -2;  // the general path's eigen G^+
  forwardSubstitute(F, mu);
  backwardSubstitute(F, mu);
  const double tol = 1e-10 * (1.0 + g.norm());
  int drop = -1;
  double worst = -tol;
  for (int c = 0; c < w; ++c) {
    const int id = fix_[static_cast<std::size_t>(c)];
    const double lo = xlo_[id], hi = xhi_[id];
    if (lo == hi) continue;  // an equality: never released
    const double signed_mu = c_[c] == hi ? mu[c] : -mu[c];
    if (signed_mu < worst) worst = signed_mu, drop = c;
  }
  return drop;
}

bool VelocitySolver::boxActiveSetLevel(Level& L, int m, SolveReport& out, bool& converged) {
  // activeSetLevel by faces: the working set W (fix_, c_) only is fixed (the rows-only null space).
  converged = false;
  for (int it = 0; it < 3 * n_ + 3; ++it) {
    boxFix(false);
    SolveReport trial;
    trial.sigma_min = 1e300;
    if (boxFace(L, m, L.bhat0, 0, false, trial) == kBoxBail) return false;
    double alpha = kInf, block_c = 0.0;
    int block = -1;
    for (int i = 0; i < n_; ++i) {
      if (bx_fixed_[static_cast<std::size_t>(i)]) continue;  // in W
      double step = 0.0, c = 0.0;
      if (!bounded::blockingStep(qp_x_[i], x_[i], xlo_[i], xhi_[i], step, c)) continue;
      if (step < alpha) alpha = step, block = i, block_c = c;
    }
    if (block >= 0) {
      qp_x_ += alpha * (x_ - qp_x_);
      fixBound(block, block_c);
      continue;
    }
    qp_x_ = x_;
    const int drop = boxWrongSignMultiplier(m);
    if (drop == -2) return false;
    if (drop < 0) {
      out = trial;
      converged = true;
      return true;
    }
    --nfix_;
    fix_[static_cast<std::size_t>(drop)] = fix_[static_cast<std::size_t>(nfix_)];
    c_[drop] = c_[nfix_];
  }
  return true;
}

bool VelocitySolver::boxActiveSet(Level& L, int m, SolveReport& rep, bool& kept) {
  // tryActiveSet without inequality rows.
  kept = false;
  keepSnsResult();
  const double tol = 1e-8 * (1.0 + L.bhat0.head(m).norm());
  double free_res = free_res2_ >= 0.0 ? std::sqrt(free_res2_) : kInf;
  if (higher_saturated_ && level_scale_ > 0.0 && level_scale_ < 1.0 && !(free_res <= tol)) {
    // The level without bounds in the rows-only null space.
    std::fill(bx_fixed_.begin(), bx_fixed_.end(), std::uint8_t{0});
    SolveReport scratch;
    scratch.sigma_min = 1e300;
    if (boxFace(L, m, L.bhat0, 0, false, scratch) == kBoxBail) return false;
    free_res = bx_r_.head(m).norm();
  }
  bool start = false;
  if (level_held_) {
    qp_x_ = sns_x_;
    start = true;
  } else if (allBoundsHeld(x_prev_)) {
    qp_x_ = x_prev_;
    start = true;
  }
  if (start) {
    std::fill(bx_fixed_.begin(), bx_fixed_.end(), std::uint8_t{0});
    if (!boxUpperFactor() || !boxActiveBoundsAt(qp_x_)) return false;
  }
  SolveReport out;
  bool converged = false;
  if (start && !boxActiveSetLevel(L, m, out, converged)) return false;
  if (converged) {
    const double res = bx_r_.head(m).norm();
    const bool full = res <= free_res + tol;
    const bool sns_scaled = level_scale_ > 0.0 && level_scale_ < 1.0;
    if (full || !level_held_ || (!sns_scaled && res < stand_res_ - tol)) {
      ++rep.active_set_levels;
      merge(out, L.priority, rep);
      countSaturated(rep);
      kept = true;
      return true;
    }
  }
  restoreSnsResult();
  return true;
}

bool VelocitySolver::solveBox(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active,
                              SolveReport& rep_out) {
  SolveReport rep = rep_out;
  np_ = 0;
  nseed_ = 0;
  x_.setZero();
  std::fill(bx_hold_.begin(), bx_hold_.end(), std::uint8_t{0});
  bool first = true;
  higher_saturated_ = false;
  int p = 0;
  // The levels whose unbounded solve holds the box are the general path's first SNS pass, fit:
  // solved as it solves them (the unbounded solve bit for bit where no bound is reached). From
  // the first level that leaves the box on, the box path.
  if (levels_.size() > 1 || n_modified_) N_.setZero(), N_.diagonal().setOnes();  // I (branch-free)
  n_modified_ = levels_.size() > 1;
  int dof = n_, seed_rank = 0;
  bool seeded = false;
  SolveReport seed;
  std::size_t k = 0;
  for (; k < levels_.size(); ++k) {
    Level& L = levels_[k];
    const int m = packLevel(L, A, b, active);
    L.packed = m;
    if (m == 0) continue;
    x_prev_ = x_;
    SolveReport trial;
    trial.sigma_min = 1e300;
    const bool last = k + 1 == levels_.size();
    want_beta_ = true;
    const int rank = runLevel(L, m, dof, first, last, trial);
    want_beta_ = false;
    if (!withinBounds(x_)) {
      // The box path's first pass of this level: this solve (x(1), its beta and residual).
      bx_seed_x_ = x_;
      beta_ = levelBeta(L, m);
      bx_r_.head(m) = L.r.head(m);
      seed = trial;
      seed_rank = rank;
      seeded = true;
      x_ = x_prev_;
      break;
    }
    merge(trial, L.priority, rep);
    first = false;
    if (!last) dof -= rank;
  }
  // The rows of the levels solved so far: the rows above for the box path (none needed where
  // every level fitted).
  for (std::size_t j = 0; k < levels_.size() && j < k; ++j) {
    const Level& H = levels_[j];
    if (H.packed == 0) continue;
    bx_S_.middleRows(p, H.packed) = H.Ahat.topRows(H.packed);
    p += H.packed;
  }
  for (; k < levels_.size(); ++k) {
    Level& L = levels_[k];
    const int m = packLevel(L, A, b, active);  // again for the level the loop above left at: the same
    L.packed = m;
    if (m == 0) continue;
    L.bhat0.head(m) = L.bhat.head(m);
    bx_S_.middleRows(p, m) = L.Ahat.topRows(m);
    bx_p_ = p;
    SolveReport lr = rep;
    if (!boxSnsLevel(L, m, first, lr, seeded ? &seed : nullptr, seed_rank)) return false;
    seeded = false;
    const bool needs = needsActiveSet(L, m);  // the general path's test, on the box path's state
    bool kept = false;
    if (opt_.active_set && needs && !boxActiveSet(L, m, rep, kept)) return false;
    if (!kept) {
      rep = lr;
      for (int c = 0; c < nfix_; ++c) bx_hold_[static_cast<std::size_t>(fix_[static_cast<std::size_t>(c)])] = 1;
    } else {
      // The active set's working set is what the levels below keep (the rows-only null space).
      std::fill(bx_hold_.begin(), bx_hold_.end(), std::uint8_t{0});
      for (int c = 0; c < nfix_; ++c) bx_hold_[static_cast<std::size_t>(fix_[static_cast<std::size_t>(c)])] = 1;
    }
    higher_saturated_ = higher_saturated_ || nfix_ > 0;
    first = false;
    p += m;
  }
  rep.box_path = true;
  rep_out = rep;
  return true;
}

}  // namespace itasc
