// The bounded solve's box path (velocity_solver_box.cpp) against the general path it stands in
// for (SolverOptions::box_path off): on random problems under a joint box, with and without
// damping, random joint and row weights and inactive rows, the same qdot and the same report
// to rounding, wherever the box path takes the problem. How often it takes it is printed and
// bounded below: a box path that declines everything would pass the equality trivially.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "alloc_counter.hpp"
#include "bounded_problems.hpp"
#include "itasc/solver/velocity_solver.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

struct Tally {
  int problems = 0, taken = 0, saturating = 0, scaled = 0, active_set = 0;
  int differ = 0;          // qdot differs, or the report does
  int report_only = 0;     // of those: the same qdot, another report
  double worst = 0.0, tol = 1e-9;
  bool expect_same = true; // fail the test on each difference
};

// One problem by both paths; fails the test on any difference where the box path took it.
void compare(const Problem& p, const Eigen::VectorXd& wq, const std::vector<double>& wy, const std::uint8_t* active,
             const SolverOptions& o, Tally& t, int trial) {
  SolverOptions general = o;
  general.box_path = false;
  VelocitySolver box(p.priority, wy, wq, Eigen::VectorXd::Constant(p.n, 1e300), o);
  VelocitySolver gen(p.priority, wy, wq, Eigen::VectorXd::Constant(p.n, 1e300), general);
  Eigen::VectorXd qb(p.n), qg(p.n);
  const SolveReport rb = box.solve(p.A, p.b, active, p.lo, p.hi, qb);
  const SolveReport rg = gen.solve(p.A, p.b, active, p.lo, p.hi, qg);
  ++t.problems;
  EXPECT_FALSE(rg.box_path);
  if (!rb.box_path) return;
  ++t.taken;
  t.saturating += rb.saturated > 0;
  t.scaled += rb.scaled;
  t.active_set += rb.active_set_levels > 0;
  const double d = (qb - qg).cwiseAbs().maxCoeff() / (1.0 + qg.cwiseAbs().maxCoeff());
  t.worst = std::max(t.worst, d);
  const bool same_q = d <= t.tol;
  const bool same = same_q && rb.status == rg.status && rb.scaled == rg.scaled &&
                    std::abs(rb.scale - rg.scale) <= 1e-9 && rb.scaled_level == rg.scaled_level &&
                    rb.saturated == rg.saturated && rb.active_set_levels == rg.active_set_levels &&
                    rb.level_not_achieved == rg.level_not_achieved && rb.worst_level == rg.worst_level &&
                    rb.clipped == rg.clipped && rb.damped == rg.damped &&
                    rb.sigma_min_bounded == rg.sigma_min_bounded &&
                    (std::abs(rb.sigma_min - rg.sigma_min) <= 1e-9 * (1.0 + rg.sigma_min) ||
                     std::max(rb.sigma_min, rg.sigma_min) <= 1e-6);  // both singular to rounding
  t.differ += !same;
  t.report_only += same_q && !same;
  EXPECT_TRUE(same || !t.expect_same) << "trial " << trial << ": |dq| " << d << ", scale " << rb.scale << " / " << rg.scale
                    << ", saturated " << rb.saturated << " / " << rg.saturated << ", active set "
                    << rb.active_set_levels << " / " << rg.active_set_levels << ", not achieved "
                    << rb.level_not_achieved << " / " << rg.level_not_achieved << ", sigma_min " << rb.sigma_min
                    << " / " << rg.sigma_min;
}

void print(const char* what, const Tally& t) {
  std::printf("[box path] %s: %d problems, taken %d (saturating %d, scaled %d, active set kept %d), "
              "worst |dq| %.2e, differ %d (the report only: %d)\n",
              what, t.problems, t.taken, t.saturating, t.scaled, t.active_set, t.worst, t.differ, t.report_only);
}

TEST(SolverBox, SameAsTheGeneralPathUndamped) {
  std::mt19937 rng(2024);
  Tally t;
  for (int trial = 0; trial < exhaustiveTrials(4000); ++trial) {
    const Problem p = randomProblem(rng, 2, 9, 3, trial % 2 ? 0.3 : 1.0, true);
    compare(p, Eigen::VectorXd::Ones(p.n), std::vector<double>(p.priority.size(), 1.0), nullptr, undamped(), t,
            trial);
  }
  print("undamped, unit weights", t);
  EXPECT_EQ(t.differ, 0);
  EXPECT_GE(t.taken, t.problems * 8 / 10);  // declines only near rounding and the certificate's case
  EXPECT_GE(t.active_set, t.taken / 20);    // the active set's branches are exercised
}

TEST(SolverBox, SameAsTheGeneralPathWithDampingWeightsAndInactiveRows) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> w(0.2, 5.0), u(0.0, 1.0);
  Tally t;
  for (int trial = 0; trial < exhaustiveTrials(4000); ++trial) {
    const Problem p = randomProblem(rng, 2, 8, 3, 0.5, true);
    Eigen::VectorXd wq(p.n);
    for (int i = 0; i < p.n; ++i) wq[i] = w(rng);
    std::vector<double> wy(p.priority.size());
    for (double& x : wy) x = w(rng);
    std::vector<std::uint8_t> active(p.priority.size(), 1);
    for (std::uint8_t& a : active) a = u(rng) < 0.85;
    SolverOptions o;  // the default damping
    compare(p, wq, wy, trial % 3 == 0 ? active.data() : nullptr, o, t, trial);
  }
  print("default damping, weights, inactive rows", t);
  EXPECT_EQ(t.differ, 0);
  EXPECT_GE(t.taken, t.problems / 2);
}

// Beyond the generator above: up to 5 levels of up to 5 rows on 3 to 12 joints (levels with
// more rows than joints), exact dependencies (a row repeated at a lower level, a row that is
// the sum of two above, a joint no row moves) and boxes from tight to wide. With the default
// damping: a level rank short by an exact dependency has sigma_min zero to rounding, and
// whether that rounding (1e-17 or 1e-8, by the order of operations) falls below a damping
// threshold near zero (undamped(): 1e-12) is rounding's choice, in either path.
TEST(SolverBox, SameAsTheGeneralPathOnDependentAndTallLevels) {
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> nd(3, 12), ld(1, 5), md(1, 5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Tally t;
  // Rank-deficient levels amplify rounding (1e-8, not 1e-9); and a bound active at the optimum
  // whose independence of the others is at rounding may join one path's working set and not
  // the other's: the same qdot, another count of saturations (allowed in 1 problem of 1000).
  t.tol = 1e-8;
  t.expect_same = false;
  for (int trial = 0; trial < exhaustiveTrials(3000); ++trial) {
    Problem p;
    p.n = nd(rng);
    const int levels = ld(rng);
    for (int k = 0; k < levels; ++k)
      for (int i = md(rng); i > 0; --i) p.priority.push_back(k + 1);
    const int rows = static_cast<int>(p.priority.size());
    p.A = gaussianMatrix(rows, p.n, rng);
    p.b = gaussianMatrix(rows, 1, rng).col(0);
    if (rows >= 2 && u(rng) < 0.3) p.A.row(rows - 1) = p.A.row(0);                    // repeated below
    if (rows >= 3 && u(rng) < 0.3) p.A.row(rows - 1) = p.A.row(0) + p.A.row(1);       // a sum of two
    if (u(rng) < 0.2) p.A.col(std::uniform_int_distribution<int>(0, p.n - 1)(rng)).setZero();  // an idle joint
    const double box = std::pow(10.0, -1.5 + 2.0 * u(rng));
    p.lo.resize(p.n);
    p.hi.resize(p.n);
    for (int i = 0; i < p.n; ++i) p.lo[i] = -box * (0.1 + u(rng)), p.hi[i] = box * (0.1 + u(rng));
    compare(p, Eigen::VectorXd::Ones(p.n), std::vector<double>(p.priority.size(), 1.0), nullptr, SolverOptions{}, t,
            trial);
  }
  print("tall and dependent levels", t);
  EXPECT_EQ(t.differ - t.report_only, 0);
  EXPECT_LE(t.report_only, std::max(1, t.problems / 1000));
  EXPECT_GE(t.taken, t.problems * 7 / 10);
}

// A level damped by the general path (nearly dependent rows, sigma_min about 7e-4 < 0.02) is
// damped alike by the box path: the same qdot to rounding, reported damped.
TEST(SolverBox, ADampedLevelIsDampedAlike) {
  Eigen::MatrixXd A(2, 3);
  A << 1.0, 0.0, 0.0, 1.0, 1e-3, 0.0;
  const Eigen::Vector2d b(0.3, 0.3);
  const Eigen::Vector3d lo = -Eigen::Vector3d::Constant(0.2), hi = Eigen::Vector3d::Constant(0.2);
  SolverOptions o, general;
  general.box_path = false;
  VelocitySolver s({1, 1}, {1.0, 1.0}, Eigen::Vector3d::Ones(), Eigen::Vector3d::Constant(1e300), o);
  VelocitySolver g({1, 1}, {1.0, 1.0}, Eigen::Vector3d::Ones(), Eigen::Vector3d::Constant(1e300), general);
  Eigen::VectorXd q(3), qg(3);
  const SolveReport r = s.solve(A, b, nullptr, lo, hi, q);
  const SolveReport rg = g.solve(A, b, nullptr, lo, hi, qg);
  EXPECT_TRUE(r.box_path);
  EXPECT_FALSE(rg.box_path);
  EXPECT_TRUE(r.damped);
  EXPECT_TRUE(rg.damped);
  EXPECT_TRUE(matrixNear(q, qg, 1e-13));
  EXPECT_NEAR(r.sigma_min, rg.sigma_min, 1e-12);
  EXPECT_EQ(r.saturated, rg.saturated);
}

// Nothing allocates on any branch the random problems reach (damped, rank short, dependent
// rows above, the certificate, the active set), by the allocation counter.
TEST(SolverBox, NoBranchAllocates) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> w(0.2, 5.0);
  long taken = 0, trials = 0;
  for (int trial = 0; trial < exhaustiveTrials(1000); ++trial, ++trials) {
    const Problem p = randomProblem(rng, 2, 9, 3, trial % 2 ? 0.3 : 1.0, true);
    Eigen::VectorXd wq(p.n);
    for (int i = 0; i < p.n; ++i) wq[i] = trial % 3 ? 1.0 : w(rng);
    VelocitySolver s(p.priority, std::vector<double>(p.priority.size(), 1.0), wq, Eigen::VectorXd::Constant(p.n, 1e300),
                     trial % 2 ? undamped() : SolverOptions{});
    Eigen::VectorXd qdot(p.n);
    taken += s.solve(p.A, p.b, nullptr, p.lo, p.hi, qdot).box_path;
    AllocationGuard g;
    (void)s.solve(p.A, p.b, nullptr, p.lo, p.hi, qdot);
    ASSERT_EQ(g.count(), 0u) << "trial " << trial;
  }
  EXPECT_GE(taken, trials * 9 / 10);
}

}  // namespace
}  // namespace itasc::test
