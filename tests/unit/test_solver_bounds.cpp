// The bounded velocity solve (SNS, velocity_solver_bounds.cpp) against independent references:
// the unbounded solve where no bound is reached (bit for bit), a closed-form task scaling, the
// strictly prioritised optimum under the bounds by enumeration of the active sets
// (lexicographic_reference.hpp), and the largest feasible task scale by bisection.
#include <gtest/gtest.h>

#include <cstdio>

#include "alloc_counter.hpp"
#include "itasc/solver/velocity_solver.hpp"
#include "bounded_problems.hpp"
#include "lexicographic_reference.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

TEST(SolverBounds, WhereNoBoundIsReachedTheResultIsTheUnboundedSolveBitForBit) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 1000; ++trial) {
    Problem p = randomProblem(rng, 2, 8, 3, 1.0);
    VelocitySolver a = makeSolver(p, SolverOptions{}), bnd = makeSolver(p, SolverOptions{});
    Eigen::VectorXd q0(p.n), q1(p.n);
    const SolveReport r0 = a.solve(p.A, p.b, q0);
    const Eigen::VectorXd lo = Eigen::VectorXd::Constant(p.n, -1e6), hi = Eigen::VectorXd::Constant(p.n, 1e6);
    const SolveReport r1 = bnd.solve(p.A, p.b, nullptr, lo, hi, q1);
    ASSERT_EQ((q0 - q1).cwiseAbs().maxCoeff(), 0.0) << "trial " << trial;
    EXPECT_EQ(r0.status, r1.status);
    EXPECT_EQ(r1.saturated, 0);
  }
}

// Level 1: x1 = 1. Level 2: x2 + x3 = 4 with |x_i| <= 1.5. The second level can reach 3 at
// most (x2 = x3 = 1.5): the largest scale is 3/4, and level 1 is untouched.
TEST(SolverBounds, ClosedFormTaskScalingKeepsTheLevelAbove) {
  Eigen::MatrixXd A(2, 3);
  A << 1, 0, 0, 0, 1, 1;
  const Eigen::VectorXd b = Eigen::Vector2d(1.0, 4.0);
  VelocitySolver s({1, 2}, {1.0, 1.0}, Eigen::VectorXd::Ones(3), Eigen::VectorXd::Constant(3, 1e300), SolverOptions{});
  Eigen::VectorXd qdot(3);
  const Eigen::VectorXd lim = Eigen::VectorXd::Constant(3, 1.5);
  const SolveReport r = s.solve(A, b, nullptr, -lim, lim, qdot);
  EXPECT_TRUE(matrixNear(qdot, Eigen::Vector3d(1.0, 1.5, 1.5), 1e-12));
  EXPECT_TRUE(r.scaled);
  EXPECT_NEAR(r.scale, 0.75, 1e-12);
  EXPECT_EQ(r.scaled_level, 2);
  EXPECT_EQ(r.status, SolverStatus::Degraded);
  // Joint velocity limits of the model are bounds too: vmax = 1.5 gives the same.
  VelocitySolver v({1, 2}, {1.0, 1.0}, Eigen::VectorXd::Ones(3), lim, SolverOptions{});
  const Eigen::VectorXd inf = Eigen::VectorXd::Constant(3, 1e300);
  (void)v.solve(A, b, nullptr, -inf, inf, qdot);
  EXPECT_TRUE(matrixNear(qdot, Eigen::Vector3d(1.0, 1.5, 1.5), 1e-12));
}

// One joint saturates; the level is then served by the others through the null space:
// x1 + x2 = 2 with x1 <= 0.5 -> x = (0.5, 1.5), the level exact, nothing scaled.
TEST(SolverBounds, ASaturatedJointIsCompensatedByTheOthers) {
  Eigen::MatrixXd A(1, 2);
  A << 1, 1;
  VelocitySolver s({1}, {1.0}, Eigen::VectorXd::Ones(2), Eigen::VectorXd::Constant(2, 1e300), SolverOptions{});
  Eigen::VectorXd qdot(2);
  const SolveReport r = s.solve(A, Eigen::VectorXd::Constant(1, 2.0), nullptr, Eigen::Vector2d(-5, -5),
                                Eigen::Vector2d(0.5, 5), qdot);
  EXPECT_TRUE(matrixNear(qdot, Eigen::Vector2d(0.5, 1.5), 1e-12));
  EXPECT_FALSE(r.scaled);
  EXPECT_EQ(r.saturated, 1);
  EXPECT_EQ(r.status, SolverStatus::Ok);
}

TEST(SolverBounds, BoundsThatDoNotOverlapFail) {
  VelocitySolver s({1}, {1.0}, Eigen::VectorXd::Ones(2), Eigen::Vector2d(1.0, 1.0), SolverOptions{});
  Eigen::MatrixXd A = Eigen::MatrixXd::Ones(1, 2);
  Eigen::VectorXd qdot = Eigen::VectorXd::Ones(2);
  EXPECT_EQ(s.solve(A, Eigen::VectorXd::Ones(1), nullptr, Eigen::Vector2d(0.2, 0), Eigen::Vector2d(0.1, 1), qdot).status,
            SolverStatus::Failed);
  EXPECT_EQ(qdot, Eigen::Vector2d::Zero());
  // Beyond the velocity limit on one side only.
  EXPECT_EQ(s.solve(A, Eigen::VectorXd::Ones(1), nullptr, Eigen::Vector2d(1.5, 0), Eigen::Vector2d(2, 1), qdot).status,
            SolverStatus::Failed);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(s.solve(A, Eigen::VectorXd::Ones(1), nullptr, Eigen::Vector2d(nan, 0), Eigen::Vector2d(1, 1), qdot).status,
            SolverStatus::Failed);
}

// 1000 random problems (2 to 7 joints, 1 to 3 levels, 2 to 14 bounds): the bounds hold, and
// the levels compare with the strictly prioritised optimum under the bounds. Where the bounds
// let every level be served in full, that optimum serves them all and SNS should too; where
// they do not, the optimum trades a level's direction for its residual and SNS scales it
// instead (keeping the direction), so the two differ by design. The test checks that the first
// level where they differ is never better served by the solve than by the optimum (else the
// reference would be wrong), counts where the solve finds a full solution that exists (with the
// active set, velocity_solver_active_set.cpp, and with SNS alone for comparison), and reports
// how far it is elsewhere.
TEST(SolverBounds, AgainstTheLexicographicOptimumByEnumeration) {
  std::mt19937 rng(5);
  const int trials = exhaustiveTrials(1000);
  int opt_full = 0, sns_full = 0, saturating = 0, scaled = 0, same_x = 0;
  int sns_only_full = 0, sns_only_same_x = 0, active_set = 0;  // SolverOptions::active_set off: SNS alone
  double worst_gap = 0.0, sum_gap = 0.0;  // residual gap at the first differing level (scaled cases)
  int gaps = 0;
  for (int trial = 0; trial < trials; ++trial) {
    Problem p = randomProblem(rng, 2, 7, 3, 1.0);
    VelocitySolver s = makeSolver(p, undamped());
    Eigen::VectorXd qdot(p.n);
    const SolveReport r = s.solve(p.A, p.b, nullptr, p.lo, p.hi, qdot);
    ASSERT_NE(r.status, SolverStatus::Failed);
    ASSERT_FALSE(r.clipped) << "trial " << trial;
    for (int i = 0; i < p.n; ++i) {
      ASSERT_GE(qdot[i], p.lo[i] - 1e-12) << "trial " << trial;
      ASSERT_LE(qdot[i], p.hi[i] + 1e-12) << "trial " << trial;
    }
    const LexicographicResult opt = lexicographicOptimum(p.Ak, p.bk, p.lo, p.hi);
    ASSERT_TRUE(opt.ok);
    SolverOptions sns_only_options = undamped();
    sns_only_options.active_set = false;
    VelocitySolver sns_only = makeSolver(p, sns_only_options);
    Eigen::VectorXd qsns(p.n);
    (void)sns_only.solve(p.A, p.b, nullptr, p.lo, p.hi, qsns);
    active_set += r.active_set_levels > 0;
    saturating += r.saturated > 0;
    scaled += r.scaled;
    // "In full": every level at the residual it has without bounds (the levels above that
    // cannot be served exactly without bounds keep their least-squares residual).
    VelocitySolver free_solver = makeSolver(p, undamped());
    Eigen::VectorXd qfree(p.n);
    (void)free_solver.solve(p.A, p.b, qfree);
    bool full_opt = true, full_sns = true;
    for (std::size_t k = 0; k < p.Ak.size(); ++k) {
      const double tol = 1e-7 * (1.0 + p.bk[k].norm());
      const double rf = (p.Ak[k] * qfree - p.bk[k]).norm();
      full_opt = full_opt && opt.residual[k] <= rf + tol;
      full_sns = full_sns && (p.Ak[k] * qdot - p.bk[k]).norm() <= rf + tol;
    }
    bool full_sns_only = true;
    for (std::size_t k = 0; k < p.Ak.size(); ++k) {
      const double tol = 1e-7 * (1.0 + p.bk[k].norm());
      full_sns_only = full_sns_only && (p.Ak[k] * qsns - p.bk[k]).norm() <= (p.Ak[k] * qfree - p.bk[k]).norm() + tol;
    }
    opt_full += full_opt;
    sns_full += full_opt && full_sns;
    sns_only_full += full_opt && full_sns_only;
    same_x += (qdot - opt.x).norm() < 1e-7 * (1.0 + opt.x.norm());
    sns_only_same_x += (qsns - opt.x).norm() < 1e-7 * (1.0 + opt.x.norm());
    for (std::size_t k = 0; k < p.Ak.size(); ++k) {
      const double scale = 1.0 + p.bk[k].norm();
      if ((p.Ak[k] * qdot - opt.images[k]).norm() <= 1e-7 * scale) continue;
      const double rs = (p.Ak[k] * qdot - p.bk[k]).norm(), ro = opt.residual[k];
      ASSERT_GE(rs, ro - 1e-7 * scale) << "trial " << trial << " level " << k + 1
                                       << ": SNS serves a level better than the lexicographic optimum";
      if (!full_opt) {
        worst_gap = std::max(worst_gap, (rs - ro) / scale);
        sum_gap += (rs - ro) / scale;
        ++gaps;
      }
      break;
    }
  }
  std::printf("bounded solve vs lexicographic optimum, %d problems: %d saturate a joint, %d scale a level, the\n"
              "  active set's result kept in %d; every level servable in full: %d, served in full: %d (SNS alone:\n"
              "  %d); qdot equal to the optimum's (minimum-norm) qdot: %d (SNS alone: %d); where not servable\n"
              "  (%d), residual gap at the first differing level: mean %.3g, worst %.3g (relative to 1 + |b_k|)\n",
              trials, saturating, scaled, active_set, opt_full, sns_full, sns_only_full, same_x, sns_only_same_x, gaps,
              gaps ? sum_gap / gaps : 0.0, worst_gap);
  EXPECT_GE(sns_full, opt_full * 99 / 100);
}

// One level that the box cannot serve in full: the task scale of SNS against the largest
// feasible scale found by bisection (feasible: some x in the box has A x = s b, decided by the
// enumeration). SNS never claims more than is feasible, keeps the direction (A qdot = s b),
// and the test counts where it finds the largest scale.
TEST(SolverBounds, TaskScaleAgainstTheLargestFeasibleScaleByBisection) {
  std::mt19937 rng(9);
  const int trials = 300;
  int found = 0, compared = 0;
  double worst = 0.0;
  for (int trial = 0; trial < trials; ++trial) {
    Problem p = randomProblem(rng, 2, 6, 1, 0.3);
    if (p.A.rows() >= p.n) continue;  // a level the box can scale (fewer rows than joints)
    VelocitySolver s = makeSolver(p, undamped());
    Eigen::VectorXd qdot(p.n);
    const SolveReport r = s.solve(p.A, p.b, nullptr, p.lo, p.hi, qdot);
    ASSERT_NE(r.status, SolverStatus::Failed);
    auto feasible = [&](double sc) {
      const LexicographicResult o = lexicographicOptimum({p.A}, {sc * p.b}, p.lo, p.hi, false);
      return o.ok && o.residual[0] < 1e-9 * (1 + p.b.norm());
    };
    double lo = 0.0, hi = 1.0;
    if (feasible(1.0)) {
      lo = 1.0;
    } else {
      for (int it = 0; it < 40; ++it) (feasible(0.5 * (lo + hi)) ? lo : hi) = 0.5 * (lo + hi);
    }
    ++compared;
    const double sns = r.scaled ? r.scale : 1.0;
    ASSERT_LE(sns, hi + 1e-9) << "trial " << trial << ": SNS claims a scale that is not feasible";
    if (lo - sns > 1e-6)
      std::printf("trial %d: n %d m %d, SNS scale %.6f (saturated %d, clipped %d), largest %.6f\n", trial, p.n,
                  static_cast<int>(p.A.rows()), sns, r.saturated, r.clipped, lo);
    EXPECT_TRUE(matrixNear(p.A * qdot, sns * p.b, 1e-9)) << "trial " << trial << ": direction not kept";
    worst = std::max(worst, lo - sns);
    found += lo - sns < 1e-6;
  }
  std::printf("task scale vs bisection, %d problems: largest scale found in %d; worst shortfall %.3g\n", compared, found,
              worst);
  EXPECT_GE(found, compared * 90 / 100);
}

// A box that excludes standing still (outside SNS's assumption; the Controller never makes
// one): the bounds still hold, by clipping where saturation cannot reach them, and the clip is
// reported.
TEST(SolverBounds, ABoxOffZeroStillHoldsAndAClipIsReported) {
  std::mt19937 rng(21);
  int clipped = 0, off = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    Problem p = randomProblem(rng, 2, 7, 3, 1.0, true);
    off += (p.lo.array() > 0).any() || (p.hi.array() < 0).any();
    VelocitySolver s = makeSolver(p, undamped());
    Eigen::VectorXd qdot(p.n);
    const SolveReport r = s.solve(p.A, p.b, nullptr, p.lo, p.hi, qdot);
    ASSERT_NE(r.status, SolverStatus::Failed);
    ASSERT_TRUE(((qdot - p.lo).array() >= -1e-12).all() && ((p.hi - qdot).array() >= -1e-12).all()) << trial;
    if (r.clipped) {
      EXPECT_EQ(r.status, SolverStatus::Degraded);
    }
    clipped += r.clipped;
  }
  std::printf("boxes off zero: %d problems with one, %d solves clipped\n", off, clipped);
}

TEST(SolverBounds, TheBoundedSolveDoesNotAllocate) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    Problem p = randomProblem(rng, 3, 7, 3, 0.3);
    VelocitySolver s = makeSolver(p, SolverOptions{});
    Eigen::VectorXd qdot(p.n);
    (void)s.solve(p.A, p.b, nullptr, p.lo, p.hi, qdot);
    AllocationGuard g;
    for (int k = 0; k < 5; ++k) (void)s.solve(p.A, p.b, nullptr, p.lo, p.hi, qdot);
    EXPECT_EQ(g.count(), 0u) << "trial " << trial;
  }
}

}  // namespace
}  // namespace itasc::test
