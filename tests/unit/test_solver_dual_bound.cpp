// The bounded solve's dual bound (SolverOptions::dual_bound; velocity_solver_active_set.cpp,
// fullServiceExcluded): where SNS scales a level at its rank stop and the bound shows that no
// point under the bounds serves the level in full, the active set and the LP certificate are
// not run. The claim is that this changes nothing but the work: the same qdot and the same
// report, bit for bit, as with the bound off, for one solve from the same solver state, by both
// paths, with and without damping, weights, inactive rows, inequality rows and boxes with a side
// at zero (a joint at its position limit); near the bound's threshold (targets just inside and
// just outside what the box can serve); and over consecutive solves on one solver to rounding
// (a skipped active set leaves the eigen path's warm start as it was). And, against an
// independent reference, that a level the bound excluded
// is indeed not servable in full: the brute-force lexicographic optimum (an enumeration of
// active sets, lexicographic_reference.hpp) leaves it a residual above that of its unbounded
// least squares. How often the bound fires is printed and bounded below: a bound that never
// fires would pass the equality trivially.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "bounded_problems.hpp"
#include "itasc/solver/velocity_solver.hpp"
#include "lexicographic_reference.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

bool sameBits(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a.array() == b.array()).all(); }

// Every field but active_set_excluded, exactly.
bool sameReport(const SolveReport& a, const SolveReport& b) {
  return a.status == b.status && a.damped == b.damped && a.level_not_achieved == b.level_not_achieved &&
         a.scaled == b.scaled && a.scale == b.scale && a.scaled_level == b.scaled_level && a.saturated == b.saturated &&
         a.inequalities_active == b.inequalities_active && a.active_set_levels == b.active_set_levels &&
         a.box_path == b.box_path && a.clipped == b.clipped && a.sigma_min == b.sigma_min &&
         a.sigma_min_bounded == b.sigma_min_bounded && a.worst_level == b.worst_level;
}

// In one problem of three, one or two joints' boxes get a side at zero (the Controller's box
// for a joint at its position limit: it may move away from the limit only).
void zeroSides(Problem& p, std::mt19937& rng, int trial) {
  if (trial % 3 != 0) return;
  std::uniform_int_distribution<int> joint(0, p.n - 1);
  for (int k = 0; k < 1 + trial % 2; ++k) {
    const int i = joint(rng);
    if ((trial / 3) % 2) p.lo[i] = 0.0;
    else p.hi[i] = 0.0;
  }
}

struct Count {
  int problems = 0, fired = 0, levels = 0, differ = 0;
};

// One problem with the bound on and off (and off: never fires); `rows` the inequality mask.
void compare(const std::vector<int>& priority, const std::vector<double>& wy, const Eigen::VectorXd& wq,
             const std::vector<std::uint8_t>& ineq, const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
             const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, const Eigen::VectorXd& rlo,
             const Eigen::VectorXd& rhi, SolverOptions o, Count& c, int trial) {
  const int n = static_cast<int>(wq.size());
  o.dual_bound = true;
  VelocitySolver with(priority, wy, wq, Eigen::VectorXd::Constant(n, 1e300), o, ineq);
  o.dual_bound = false;
  VelocitySolver without(priority, wy, wq, Eigen::VectorXd::Constant(n, 1e300), o, ineq);
  Eigen::VectorXd q1(n), q0(n);
  const SolveReport r1 = with.solve(A, b, nullptr, lo, hi, rlo, rhi, q1);
  const SolveReport r0 = without.solve(A, b, nullptr, lo, hi, rlo, rhi, q0);
  ++c.problems;
  c.fired += r1.active_set_excluded > 0;
  c.levels += r1.active_set_excluded;
  EXPECT_EQ(r0.active_set_excluded, 0);
  const bool same = sameBits(q1, q0) && sameReport(r1, r0);
  c.differ += !same;
  EXPECT_TRUE(same) << "trial " << trial << ": |dq| " << (q1 - q0).cwiseAbs().maxCoeff() << ", scale " << r1.scale
                    << " / " << r0.scale << ", active set " << r1.active_set_levels << " / " << r0.active_set_levels;
}

void print(const char* what, const Count& c) {
  std::printf("[dual bound] %s: %d problems, the bound fired in %d (%d levels), differ %d\n", what, c.problems, c.fired,
              c.levels, c.differ);
}

TEST(SolverDualBound, TheSameResultBitForBitAsWithoutIt) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> w(0.2, 5.0);
  Count box, general, weighted, weighted_general;
  for (int trial = 0; trial < exhaustiveTrials(20000); ++trial) {
    Problem p = randomProblem(rng, 2, 9, 3, trial % 2 ? 0.3 : 1.0, true);
    zeroSides(p, rng, trial);
    const std::vector<std::uint8_t> none(p.priority.size(), 0);
    const Eigen::VectorXd inf = Eigen::VectorXd::Constant(p.A.rows(), 1e300);
    const std::vector<double> ones(p.priority.size(), 1.0);
    SolverOptions o = trial % 3 ? undamped() : SolverOptions{};
    compare(p.priority, ones, Eigen::VectorXd::Ones(p.n), none, p.A, p.b, p.lo, p.hi, -inf, inf, o, box, trial);
    o.box_path = false;
    compare(p.priority, ones, Eigen::VectorXd::Ones(p.n), none, p.A, p.b, p.lo, p.hi, -inf, inf, o, general, trial);
    Eigen::VectorXd wq(p.n);
    for (int i = 0; i < p.n; ++i) wq[i] = w(rng);
    std::vector<double> wy(p.priority.size());
    for (double& x : wy) x = w(rng);
    compare(p.priority, wy, wq, none, p.A, p.b, p.lo, p.hi, -inf, inf, SolverOptions{}, weighted, trial);
    SolverOptions g;
    g.box_path = false;
    compare(p.priority, wy, wq, none, p.A, p.b, p.lo, p.hi, -inf, inf, g, weighted_general, trial);
  }
  print("box path", box);
  print("general path", general);
  print("box path, default damping, weights", weighted);
  print("general path, default damping, weights", weighted_general);
  for (const Count* c : {&box, &general, &weighted, &weighted_general}) {
    EXPECT_EQ(c->differ, 0);
    EXPECT_GE(c->fired, c->problems / 20);
  }
}

// With inequality rows (the general path; the bound leaves them out, a relaxation): 1 or 2
// rows l <= c x <= u at random levels, the interval holding 0.
TEST(SolverDualBound, TheSameResultWithInequalityRows) {
  std::mt19937 rng(32);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Count c;
  for (int trial = 0; trial < exhaustiveTrials(10000); ++trial) {
    const Problem p = randomProblem(rng, 2, 8, 3, trial % 2 ? 0.3 : 1.0);
    const int m = static_cast<int>(p.A.rows()), k = 1 + trial % 2;
    Eigen::MatrixXd A(m + k, p.n);
    A.topRows(m) = p.A;
    A.bottomRows(k) = gaussianMatrix(k, p.n, rng);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(m + k), rlo = Eigen::VectorXd::Constant(m + k, -1e300),
                    rhi = Eigen::VectorXd::Constant(m + k, 1e300);
    b.head(m) = p.b;
    std::vector<int> priority = p.priority;
    std::vector<std::uint8_t> ineq(static_cast<std::size_t>(m), 0);
    for (int r = 0; r < k; ++r) {
      priority.push_back(1 + static_cast<int>(u(rng) * p.priority.back()));
      ineq.push_back(1);
      rlo[m + r] = -(0.05 + u(rng));
      rhi[m + r] = 0.05 + u(rng);
    }
    compare(priority, std::vector<double>(priority.size(), 1.0), Eigen::VectorXd::Ones(p.n), ineq, A, b, p.lo, p.hi,
            rlo, rhi, trial % 3 ? undamped() : SolverOptions{}, c, trial);
  }
  print("general path, inequality rows", c);
  EXPECT_EQ(c.differ, 0);
  EXPECT_GE(c.fired, c.problems / 50);
}

// Near the threshold: one level, its target scaled to t (1 -+ 1e-3) with t the largest scale
// the solve serves in full (bisection with the bound off; the active set serves every level
// servable in full, test_solver_bounds.cpp): just inside, the bound must not fire and the level
// is served in full; just outside, it may. Both the same as with the bound off.
TEST(SolverDualBound, TheSameResultNearItsThreshold) {
  std::mt19937 rng(34);
  Count inside, outside;
  int bracketed = 0;
  for (int trial = 0; trial < exhaustiveTrials(1500); ++trial) {
    Problem p = randomProblem(rng, 2, 8, 1, 0.5);
    zeroSides(p, rng, trial);
    SolverOptions off = trial % 2 ? undamped() : SolverOptions{};
    off.box_path = trial % 4 < 2;
    off.dual_bound = false;
    VelocitySolver s = makeSolver(p, off);
    Eigen::VectorXd q(p.n);
    auto full = [&](double t) {
      const Eigen::VectorXd b = t * p.b;
      const SolveReport r = s.solve(p.A, b, nullptr, p.lo, p.hi, q);
      return !r.scaled && !r.level_not_achieved;
    };
    double lo = 0.0, hi = 1.0;
    while (full(hi) && hi < 1e6) lo = hi, hi *= 2.0;
    if (!full(lo) || full(hi)) continue;  // (a level not served in full even near zero: damped, rank short)
    for (int it = 0; it < 50; ++it) {
      const double mid = 0.5 * (lo + hi);
      (full(mid) ? lo : hi) = mid;
    }
    ++bracketed;
    const Eigen::VectorXd inf = Eigen::VectorXd::Constant(p.A.rows(), 1e300);
    const std::vector<std::uint8_t> none(p.priority.size(), 0);
    const std::vector<double> ones(p.priority.size(), 1.0);
    const Eigen::VectorXd b_in = lo * (1.0 - 1e-3) * p.b, b_out = hi * (1.0 + 1e-3) * p.b;
    const Count before = inside;
    compare(p.priority, ones, Eigen::VectorXd::Ones(p.n), none, p.A, b_in, p.lo, p.hi, -inf, inf, off, inside, trial);
    EXPECT_EQ(inside.fired, before.fired) << "trial " << trial << ": the bound fired on a level servable in full";
    compare(p.priority, ones, Eigen::VectorXd::Ones(p.n), none, p.A, b_out, p.lo, p.hi, -inf, inf, off, outside, trial);
  }
  print("just inside the servable targets", inside);
  print("just outside", outside);
  EXPECT_EQ(inside.differ + outside.differ, 0);
  EXPECT_EQ(inside.fired, 0);
  EXPECT_GE(bracketed, exhaustiveTrials(1500) / 2);
  EXPECT_GE(outside.fired, bracketed / 4);
}

// Consecutive solves on one solver with the bound on and one with it off, with active-row
// masks: the same qdot to rounding (the eigen path's warm start may differ where an active set
// was skipped) and the same discrete report.
TEST(SolverDualBound, ConsecutiveSolvesAgreeToRounding) {
  std::mt19937 rng(35);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int solves = 0, fired = 0, differ = 0;
  double worst = 0.0;
  for (int trial = 0; trial < exhaustiveTrials(200); ++trial) {
    Problem p = randomProblem(rng, 3, 8, 3, 0.5, true);
    zeroSides(p, rng, trial);
    SolverOptions on = trial % 3 == 0 ? SolverOptions{} : undamped(), off = on;
    on.box_path = off.box_path = trial % 2 == 0;
    on.cholesky_fast_path = off.cholesky_fast_path = trial % 5 != 0;
    off.dual_bound = false;
    VelocitySolver a = makeSolver(p, on), b = makeSolver(p, off);
    Eigen::VectorXd qa(p.n), qb(p.n);
    for (int k = 0; k < 50; ++k, ++solves) {
      // a slowly turning target, rows dropped now and then
      const Eigen::VectorXd target = p.b * (1.0 + 0.5 * std::sin(0.2 * k)) + 0.1 * gaussianMatrix(p.b.size(), 1, rng).col(0);
      std::vector<std::uint8_t> active(p.priority.size(), 1);
      for (std::uint8_t& x : active) x = u(rng) < 0.9;
      const SolveReport ra = a.solve(p.A, target, active.data(), p.lo, p.hi, qa);
      const SolveReport rb = b.solve(p.A, target, active.data(), p.lo, p.hi, qb);
      fired += ra.active_set_excluded > 0;
      const double d = (qa - qb).cwiseAbs().maxCoeff() / (1.0 + qb.cwiseAbs().maxCoeff());
      worst = std::max(worst, d);
      const bool same = d <= 1e-10 && ra.status == rb.status && ra.scaled == rb.scaled &&
                        ra.scaled_level == rb.scaled_level && ra.saturated == rb.saturated &&
                        ra.active_set_levels == rb.active_set_levels && ra.box_path == rb.box_path &&
                        ra.level_not_achieved == rb.level_not_achieved && ra.clipped == rb.clipped;
      differ += !same;
      EXPECT_TRUE(same) << "trial " << trial << " solve " << k << ": |dq| " << d;
    }
  }
  std::printf("[dual bound] consecutive solves: %d, the bound fired in %d, differ %d, worst |dq| %.2e\n", solves, fired,
              differ, worst);
  EXPECT_GE(fired, solves / 20);
}

// One level: where the bound fired, the brute-force optimum under the box leaves the level a
// residual above its unbounded least squares' (undamped, unit weights: the reference's problem).
TEST(SolverDualBound, AnExcludedLevelIsNotServableInFull) {
  std::mt19937 rng(33);
  int fired = 0, checked = 0;
  for (int trial = 0; trial < exhaustiveTrials(2000); ++trial) {
    const Problem p = randomProblem(rng, 2, 8, 1, trial % 2 ? 0.3 : 1.0);
    VelocitySolver s = makeSolver(p, undamped());
    Eigen::VectorXd q(p.n);
    const SolveReport r = s.solve(p.A, p.b, nullptr, p.lo, p.hi, q);
    if (r.active_set_excluded == 0) continue;
    ++fired;
    const LexicographicResult ref = lexicographicOptimum(p.Ak, p.bk, p.lo, p.hi);
    ASSERT_TRUE(ref.ok) << "trial " << trial;
    const Eigen::VectorXd free = p.A.completeOrthogonalDecomposition().solve(p.b);
    const double free_res = (p.A * free - p.b).norm();
    EXPECT_GT(ref.residual[0], free_res + 1e-8 * (1.0 + p.b.norm())) << "trial " << trial;
    ++checked;
  }
  std::printf("[dual bound] one level: fired in %d of %d problems, each checked against the enumeration\n", fired,
              exhaustiveTrials(2000));
  EXPECT_GE(checked, exhaustiveTrials(2000) / 20);
}

}  // namespace
}  // namespace itasc::test
