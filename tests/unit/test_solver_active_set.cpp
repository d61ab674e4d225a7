// The bounded solve's active set (velocity_solver_active_set.cpp) on problems small enough to
// check by hand or by the enumeration reference (lexicographic_reference.hpp), each beside SNS
// alone (SolverOptions::active_set off): a level SNS scales that can be served in full, a
// saturation of a level above that keeps a lower level from its optimum, and the scale SNS
// reports where no point serves the level in full (the active set then changes nothing).
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "bounded_problems.hpp"
#include "itasc/solver/velocity_solver.hpp"
#include "lexicographic_reference.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

SolverOptions snsAlone() {
  SolverOptions o = undamped();
  o.active_set = false;
  return o;
}

VelocitySolver unitSolver(const std::vector<int>& priority, int n, const SolverOptions& o) {
  return VelocitySolver(priority, std::vector<double>(priority.size(), 1.0), Eigen::VectorXd::Ones(n),
                        Eigen::VectorXd::Constant(n, 1e300), o);
}

// Two rows on three joints (found by search among random problems): SNS saturates x2 and x3 at
// their upper bounds and scales the level to 0.987; with x2 released (inside its box) the level
// is served in full, as the enumeration of the active sets confirms.
TEST(SolverActiveSet, ALevelSnsScalesIsServedInFullWhereABoundIsReleased) {
  Eigen::MatrixXd A(2, 3);
  A << -0.657977, 0.318142, 1.71758, -1.37642, 0.941223, 1.21402;
  const Eigen::Vector2d b(1.12153, 1.08469);
  const Eigen::Vector3d lo(-0.808725, -0.67936, -0.508062), hi(0.120653, 0.101466, 0.535171);
  const LexicographicResult opt = lexicographicOptimum({A}, {b}, lo, hi);
  ASSERT_TRUE(opt.ok);
  ASSERT_LT(opt.residual[0], 1e-9);  // servable in full

  Eigen::VectorXd q(3), q_sns(3);
  VelocitySolver sns = unitSolver({1, 1}, 3, snsAlone());
  const SolveReport r_sns = sns.solve(A, b, nullptr, lo, hi, q_sns);
  EXPECT_TRUE(r_sns.scaled);
  EXPECT_LT(r_sns.scale, 0.99);
  EXPECT_NEAR(q_sns[1], hi[1], 1e-12);  // x2 saturated

  VelocitySolver s = unitSolver({1, 1}, 3, undamped());
  const SolveReport r = s.solve(A, b, nullptr, lo, hi, q);
  EXPECT_EQ(r.active_set_levels, 1);
  EXPECT_FALSE(r.scaled);
  EXPECT_EQ(r.status, SolverStatus::Ok);
  EXPECT_TRUE(matrixNear(A * q, b, 1e-12));
  EXPECT_LT(q[1], hi[1] - 1e-3);  // x2 released
  EXPECT_TRUE(((q - lo).array() >= -1e-12).all() && ((hi - q).array() >= -1e-12).all());
}

// Level 1: x1 + x2 = 2.5 under x1 <= 2, x2 <= 1. The minimum-norm (1.25, 1.25) crosses x2's
// bound: SNS saturates it, x = (1.5, 1), level 1 in full. Level 2: x1 = 2. SNS keeps x2 at its
// bound, which leaves level 2 no freedom (residual 0.5); the lexicographic optimum moves along
// level 1's null space (1, -1) off x2's bound to x = (2, 0.5), both levels in full.
TEST(SolverActiveSet, ALowerLevelReleasesASaturationOfTheLevelAbove) {
  Eigen::MatrixXd A(2, 2);
  A << 1, 1, 1, 0;
  const Eigen::Vector2d b(2.5, 2.0), lo(-3.0, -3.0), hi(2.0, 1.0);
  Eigen::VectorXd q(2), q_sns(2);
  VelocitySolver sns = unitSolver({1, 2}, 2, snsAlone());
  (void)sns.solve(A, b, nullptr, lo, hi, q_sns);
  EXPECT_TRUE(matrixNear(q_sns, Eigen::Vector2d(1.5, 1.0), 1e-12));

  VelocitySolver s = unitSolver({1, 2}, 2, undamped());
  const SolveReport r = s.solve(A, b, nullptr, lo, hi, q);
  EXPECT_TRUE(matrixNear(q, Eigen::Vector2d(2.0, 0.5), 1e-12));
  EXPECT_EQ(r.active_set_levels, 1);
  EXPECT_FALSE(r.level_not_achieved);
  const LexicographicResult opt = lexicographicOptimum({A.topRows(1), A.bottomRows(1)},
                                                       {b.head(1), b.tail(1)}, lo, hi);
  ASSERT_TRUE(opt.ok);
  EXPECT_TRUE(matrixNear(q, opt.x, 1e-9));
}

// x1 + x2 = 4 under |x_i| <= 1.5: no point serves the level in full (3 at most). SNS scales it
// to 3/4 keeping its direction; the active set is not tried (the scale is shown the largest) or
// not kept, so the result is SNS's, bit for bit.
TEST(SolverActiveSet, WhereNoPointServesTheLevelSnsScaleStands) {
  const Eigen::MatrixXd A = Eigen::MatrixXd::Ones(1, 2);
  const Eigen::VectorXd b = Eigen::VectorXd::Constant(1, 4.0);
  const Eigen::Vector2d lim(1.5, 1.5);
  Eigen::VectorXd q(2), q_sns(2);
  VelocitySolver sns = unitSolver({1}, 2, snsAlone()), s = unitSolver({1}, 2, undamped());
  const SolveReport r_sns = sns.solve(A, b, nullptr, -lim, lim, q_sns);
  const SolveReport r = s.solve(A, b, nullptr, -lim, lim, q);
  EXPECT_EQ(r.active_set_levels, 0);
  EXPECT_NEAR(r.scale, 0.75, 1e-12);
  EXPECT_EQ(r.scale, r_sns.scale);
  for (int i = 0; i < 2; ++i) EXPECT_EQ(q[i], q_sns[i]);
}

// With the default, damped options (the enumeration tests run undamped), over 3000 random
// problems (2 to 7 joints, 1 to 3 levels, a box of half the scale): the bounds hold, and at the
// first level where the two differ the active set never serves it worse than SNS alone (it is
// kept only where it serves a level in full or better); the count where it serves it better.
// A level SNS serves at scale 0 (its best pass cannot move it towards its target within the
// box: here a square level whose box has a side at zero, the Controller's box for a joint at
// its position limit, and a target beyond the box) is not "scaled": the active set's result is
// kept wherever its residual is smaller, and a certificate that zero is the largest scale must
// not keep the active set from trying. One level, undamped: the residual is the brute-force
// optimum's (lexicographic_reference.hpp) wherever SNS ends at scale 0.
TEST(SolverActiveSet, ALevelAtScaleZeroGetsTheOptimumResidual) {
  std::mt19937 rng(36);
  std::uniform_int_distribution<int> nd(2, 6);
  int at_zero = 0, improved = 0;
  for (int trial = 0; trial < exhaustiveTrials(2000); ++trial) {
    Problem p;
    p.n = nd(rng);
    p.priority.assign(static_cast<std::size_t>(p.n), 1);
    p.A = gaussianMatrix(p.n, p.n, rng);
    p.b = 3.0 * gaussianMatrix(p.n, 1, rng).col(0);
    p.lo = -Eigen::VectorXd::Constant(p.n, 0.5);
    p.hi = Eigen::VectorXd::Constant(p.n, 0.5);
    const int j = trial % p.n;
    if (trial % 2) p.lo[j] = 0.0;
    else p.hi[j] = 0.0;
    p.Ak = {p.A};
    p.bk = {p.b};
    SolverOptions sns = undamped();
    sns.active_set = false;
    VelocitySolver alone = makeSolver(p, sns), s = makeSolver(p, undamped());
    Eigen::VectorXd q0(p.n), q(p.n);
    const SolveReport r0 = alone.solve(p.A, p.b, nullptr, p.lo, p.hi, q0);
    if (!(r0.scaled && r0.scale == 0.0)) continue;
    ++at_zero;
    (void)s.solve(p.A, p.b, nullptr, p.lo, p.hi, q);
    const LexicographicResult ref = lexicographicOptimum(p.Ak, p.bk, p.lo, p.hi);
    ASSERT_TRUE(ref.ok) << "trial " << trial;
    const double res = (p.A * q - p.b).norm(), res_sns = (p.A * q0 - p.b).norm();
    EXPECT_NEAR(res, ref.residual[0], 1e-8 * (1.0 + p.b.norm())) << "trial " << trial << ": SNS alone " << res_sns;
    improved += res < res_sns - 1e-8;
  }
  std::printf("level at scale 0 (square levels, a box side at zero), %d problems: SNS at scale 0 in %d, the active "
              "set's smaller residual kept in %d\n",
              exhaustiveTrials(2000), at_zero, improved);
  EXPECT_GE(at_zero, exhaustiveTrials(2000) / 20);
  EXPECT_GE(improved, at_zero / 2);
}

TEST(SolverActiveSet, WithDampingNeverWorseThanSnsAloneAtTheFirstLevelWhereTheyDiffer) {
  std::mt19937 rng(99);
  int kept = 0, better = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Problem p = randomProblem(rng, 2, 7, 3, 0.5);
    SolverOptions sns_options;
    sns_options.active_set = false;
    VelocitySolver a = makeSolver(p, SolverOptions{}), b = makeSolver(p, sns_options);
    Eigen::VectorXd qa(p.n), qb(p.n);
    const SolveReport ra = a.solve(p.A, p.b, nullptr, p.lo, p.hi, qa);
    (void)b.solve(p.A, p.b, nullptr, p.lo, p.hi, qb);
    ASSERT_TRUE(qa.allFinite()) << "trial " << trial;
    ASSERT_TRUE(((qa - p.lo).array() >= -1e-12).all() && ((p.hi - qa).array() >= -1e-12).all()) << "trial " << trial;
    kept += ra.active_set_levels > 0;
    for (std::size_t k = 0; k < p.Ak.size(); ++k) {
      const double ra_k = (p.Ak[k] * qa - p.bk[k]).norm(), rb_k = (p.Ak[k] * qb - p.bk[k]).norm();
      const double tol = 1e-9 * (1.0 + p.bk[k].norm());
      if (std::abs(ra_k - rb_k) <= tol) continue;
      ASSERT_LT(ra_k, rb_k) << "trial " << trial << " level " << k + 1 << ": served worse than by SNS alone";
      ++better;
      break;
    }
  }
  std::printf("damped solves, 3000 problems: the active set's result kept in %d, a level served better than by\n"
              "  SNS alone in %d, worse in none\n", kept, better);
  EXPECT_GT(better, 0);
}

}  // namespace
}  // namespace itasc::test
