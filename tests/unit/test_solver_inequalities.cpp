// Output inequalities in the bounded solve (issue 14 item 4; velocity_solver.hpp "Inequality
// rows"): against the strictly prioritised optimum under the joint box and the inequality rows
// by enumeration of the active sets (lexicographic_reference.hpp), and the properties that
// need no reference: a bound never reached changes nothing (bit for bit), the higher levels'
// rows are kept, nothing allocates.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <sstream>
#include <string>

#include "alloc_counter.hpp"
#include "bounded_problems.hpp"
#include "itasc/solver/velocity_solver.hpp"
#include "lexicographic_reference.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A Problem (bounded_problems.hpp) plus q inequality rows l <= c x <= u at random levels,
// appended after the equality rows: the solver's rows (A, b, priority, inequality mask, row
// bounds) and the reference's per-level inequalities. The interval holds 0 (the velocity
// damper of an output inside its bounds), one side infinite in one row of five.
struct InequalityProblem {
  Problem p;
  std::vector<LevelInequalities> ineq;
  Eigen::MatrixXd A;
  Eigen::VectorXd b, rlo, rhi;
  std::vector<int> priority;
  std::vector<std::uint8_t> mask;
};

InequalityProblem randomInequalityProblem(std::mt19937& rng, int n_max, int max_rows, int max_total, double width) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  InequalityProblem q;
  q.p = randomProblem(rng, 2, n_max, 3, 1.0);
  const int n = q.p.n, levels = static_cast<int>(q.p.Ak.size());
  const int rows = std::min(std::uniform_int_distribution<int>(1, max_rows)(rng), std::max(1, max_total - n));
  q.ineq.assign(static_cast<std::size_t>(levels), LevelInequalities{Eigen::MatrixXd(0, n), Eigen::VectorXd(0), Eigen::VectorXd(0)});
  const int m = static_cast<int>(q.p.A.rows());
  q.A.resize(m + rows, n);
  q.A.topRows(m) = q.p.A;
  q.b = Eigen::VectorXd::Zero(m + rows);
  q.b.head(m) = q.p.b;
  q.rlo = Eigen::VectorXd::Constant(m + rows, -kInf);
  q.rhi = Eigen::VectorXd::Constant(m + rows, kInf);
  q.priority = q.p.priority;
  q.mask.assign(static_cast<std::size_t>(m), 0);
  for (int r = 0; r < rows; ++r) {
    const int k = std::uniform_int_distribution<int>(0, levels - 1)(rng);
    const Eigen::MatrixXd c = gaussianMatrix(1, n, rng);
    double lo = -width * (0.05 + u(rng)), hi = width * (0.05 + u(rng));
    const double side = u(rng);
    if (side < 0.1) lo = -kInf;
    else if (side < 0.2) hi = kInf;
    q.A.row(m + r) = c.row(0);
    q.rlo[m + r] = lo;
    q.rhi[m + r] = hi;
    q.priority.push_back(k + 1);
    q.mask.push_back(1);
    LevelInequalities& L = q.ineq[static_cast<std::size_t>(k)];
    const Eigen::Index i = L.C.rows();
    L.C.conservativeResize(i + 1, n);
    L.C.row(i) = c.row(0);
    L.l.conservativeResize(i + 1);
    L.l[i] = lo;
    L.u.conservativeResize(i + 1);
    L.u[i] = hi;
  }
  return q;
}

std::string describe(const InequalityProblem& q) {
  std::ostringstream o;
  o << "n " << q.p.n << "\nA|b|rlo|rhi|priority|ineq\n";
  for (Eigen::Index i = 0; i < q.A.rows(); ++i)
    o << q.A.row(i) << " | " << q.b[i] << " | " << q.rlo[i] << " | " << q.rhi[i] << " | " << q.priority[static_cast<std::size_t>(i)]
      << " | " << int(q.mask[static_cast<std::size_t>(i)]) << "\n";
  o << "lo " << q.p.lo.transpose() << "\nhi " << q.p.hi.transpose();
  return o.str();
}

VelocitySolver makeInequalitySolver(const InequalityProblem& q, const SolverOptions& o) {
  return VelocitySolver(q.priority, std::vector<double>(q.priority.size(), 1.0), Eigen::VectorXd::Ones(q.p.n),
                        Eigen::VectorXd::Constant(q.p.n, 1e300), o, q.mask);
}

// Over 1000 random problems (2 to 7 joints, 1 to 3 levels, 1 to 3 inequality rows, the 2n
// joint bounds): the inequalities hold wherever the reference finds them feasible, but where a
// level above was scaled (SNS's task scale: that level's image is not the optimum's); the first
// level where the bounded solve and the optimum differ is never better served by the solve
// (else the reference would be wrong); and the figures: q̇ equal to the optimum's, the
// largest difference, every level served in full where the optimum can.
TEST(SolverInequalities, AgainstTheLexicographicOptimumByEnumeration) {
  std::mt19937 rng(17);
  const int trials = exhaustiveTrials(1000);
  int compared = 0, infeasible = 0, violated = 0, active = 0, same_x = 0, opt_full = 0, sns_full = 0, scaled = 0;
  int same_x_full = 0, sns_only_violated = 0, sns_only_full = 0;  // SolverOptions::active_set off
  double max_diff = 0.0, max_diff_full = 0.0, worst_violation = 0.0;
  for (int trial = 0; trial < trials; ++trial) {
    InequalityProblem q = randomInequalityProblem(rng, 7, 3, 9, 0.4);
    const Problem& p = q.p;
    VelocitySolver s = makeInequalitySolver(q, undamped());
    Eigen::VectorXd qdot(p.n);
    const SolveReport r = s.solve(q.A, q.b, nullptr, p.lo, p.hi, q.rlo, q.rhi, qdot);
    ASSERT_NE(r.status, SolverStatus::Failed) << "trial " << trial;
    for (int i = 0; i < p.n; ++i) {
      ASSERT_GE(qdot[i], p.lo[i] - 1e-12) << "trial " << trial;
      ASSERT_LE(qdot[i], p.hi[i] + 1e-12) << "trial " << trial;
    }
    const LexicographicResult opt = lexicographicOptimumWithInequalities(p.Ak, p.bk, p.lo, p.hi, q.ineq);
    if (!opt.ok) {  // some level's inequalities cannot be held under the levels above
      ++infeasible;
      continue;
    }
    ++compared;
    active += r.inequalities_active > 0;
    scaled += r.scaled;
    const int m = static_cast<int>(p.A.rows());
    SolverOptions sns_only_options = undamped();
    sns_only_options.active_set = false;
    VelocitySolver sns_only = makeInequalitySolver(q, sns_only_options);
    Eigen::VectorXd qsns(p.n);
    (void)sns_only.solve(q.A, q.b, nullptr, p.lo, p.hi, q.rlo, q.rhi, qsns);
    {
      bool v = false, full = true;
      for (Eigen::Index i = m; i < q.A.rows(); ++i) {
        const double y = q.A.row(i).dot(qsns);
        v = v || y < q.rlo[i] - 1e-8 || y > q.rhi[i] + 1e-8;
      }
      VelocitySolver f = makeSolver(p, undamped());
      Eigen::VectorXd qf(p.n);
      (void)f.solve(p.A, p.b, qf);
      for (std::size_t k = 0; k < p.Ak.size(); ++k) {
        const double tol = 1e-7 * (1.0 + p.bk[k].norm());
        full = full && opt.residual[k] <= (p.Ak[k] * qf - p.bk[k]).norm() + tol &&
               (p.Ak[k] * qsns - p.bk[k]).norm() <= (p.Ak[k] * qf - p.bk[k]).norm() + tol;
      }
      sns_only_violated += v;
      sns_only_full += !v && full;
    }
    bool problem_violation = false;
    for (Eigen::Index i = m; i < q.A.rows(); ++i) {
      const double v = q.A.row(i).dot(qdot);
      const double viol = std::max({0.0, q.rlo[i] - v, v - q.rhi[i]});
      worst_violation = std::max(worst_violation, viol);
      if (viol > 1e-8) problem_violation = true;
    }
    violated += problem_violation;
    if (problem_violation) {
      // Only below a level served less well than by the optimum (scaled by SNS, or stood still):
      // its image is then not the optimum's, and the levels below hold their inequalities over
      // another set than the reference's.
      bool worse_above = false;
      for (std::size_t k = 0; k < p.Ak.size() && !worse_above; ++k) {
        const double scale = 1.0 + p.bk[k].norm();
        if ((p.Ak[k] * qdot - opt.images[k]).norm() <= 1e-7 * scale) continue;
        worse_above = (p.Ak[k] * qdot - p.bk[k]).norm() > opt.residual[k] + 1e-7 * scale;
        break;
      }
      EXPECT_TRUE(worse_above) << "trial " << trial << ": an inequality not held below levels served as by the optimum\n"
                               << describe(q);
      EXPECT_EQ(r.status, SolverStatus::Degraded) << "trial " << trial << ": an inequality not held, not reported";
      EXPECT_TRUE(r.level_not_achieved) << "trial " << trial << "\n" << describe(q);
      continue;  // the greedy saturation missed a feasible point: counted, not compared
    }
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
    opt_full += full_opt;
    sns_full += full_opt && full_sns;
    const double diff = (qdot - opt.x).cwiseAbs().maxCoeff();
    max_diff = std::max(max_diff, diff);
    const bool same = diff < 1e-7 * (1.0 + opt.x.norm());
    same_x += same;
    if (full_opt && full_sns) {
      same_x_full += same;
      max_diff_full = std::max(max_diff_full, diff);
    }
    for (std::size_t k = 0; k < p.Ak.size(); ++k) {
      const double scale = 1.0 + p.bk[k].norm();
      if ((p.Ak[k] * qdot - opt.images[k]).norm() <= 1e-7 * scale) continue;
      const double rs = (p.Ak[k] * qdot - p.bk[k]).norm(), ro = opt.residual[k];
      ASSERT_GE(rs, ro - 1e-7 * scale) << "trial " << trial << " level " << k + 1
                                       << ": the solve serves a level better than the lexicographic optimum";
      break;
    }
  }
  std::printf("output inequalities vs lexicographic optimum, %d problems (%d with inequalities infeasible under the\n"
              "  levels above, left out): %d compared, an inequality active in %d, a level scaled in %d;\n"
              "  an inequality the solve did not hold where the optimum does: %d (worst violation %.3g, reported\n"
              "  as level not achieved); qdot equal to the optimum's (minimum-norm) qdot: %d (max |dqdot| %.3g);\n"
              "  every level servable in full: %d, served in full: %d (of these, qdot equal: %d, max |dqdot| %.3g);\n"
              "  SNS alone: an inequality not held in %d, every level servable served in full in %d\n",
              trials, infeasible, compared, active, scaled, violated, worst_violation, same_x, max_diff, opt_full,
              sns_full, same_x_full, max_diff_full, sns_only_violated, sns_only_full);
  EXPECT_LE(violated, compared * 2 / 100);  // 6 of 772 measured (0.8%); 2 of 191 with a quarter of the trials
  EXPECT_GE(compared, trials * 7 / 10);
  EXPECT_GE(sns_full, opt_full * 99 / 100);
}

// An inequality row that is never reached changes nothing: the result is the solve without
// it, bit for bit (and so the unbounded solve's where no joint bound is reached either).
TEST(SolverInequalities, AnInequalityNotReachedChangesNothingBitForBit) {
  std::mt19937 rng(23);
  for (int trial = 0; trial < 500; ++trial) {
    InequalityProblem q = randomInequalityProblem(rng, 7, 3, 10, 1e6);  // wide: never reached
    VelocitySolver with = makeInequalitySolver(q, SolverOptions{});
    // Without inequality rows the box path would take the problem (the same to rounding, not
    // bit for bit: test_solver_box.cpp); the general path is what the inequality rows join.
    SolverOptions general;
    general.box_path = false;
    VelocitySolver without = makeSolver(q.p, general);
    Eigen::VectorXd a(q.p.n), b(q.p.n);
    const SolveReport ra = with.solve(q.A, q.b, nullptr, q.p.lo, q.p.hi, q.rlo, q.rhi, a);
    const SolveReport rb = without.solve(q.p.A, q.p.b, nullptr, q.p.lo, q.p.hi, b);
    EXPECT_EQ(ra.inequalities_active, 0) << trial;
    EXPECT_EQ(ra.status, rb.status) << trial;
    for (int i = 0; i < q.p.n; ++i) ASSERT_EQ(a[i], b[i]) << "trial " << trial;
  }
}

// One joint, two rows: y = qdot wants 1 at priority 2, an inequality qdot <= 0.3 at priority 1
// holds it; at priority 3 it cannot (a lower level never changes a higher one).
TEST(SolverInequalities, PriorityOfTheInequalityDecides) {
  const Eigen::MatrixXd A = Eigen::MatrixXd::Ones(2, 1);
  const Eigen::VectorXd b = (Eigen::VectorXd(2) << 1.0, 0.0).finished();
  const Eigen::VectorXd rlo = (Eigen::VectorXd(2) << -kInf, -kInf).finished();
  const Eigen::VectorXd rhi = (Eigen::VectorXd(2) << kInf, 0.3).finished();
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(1, -2.0), hi = Eigen::VectorXd::Constant(1, 2.0);
  for (int pb : {1, 3}) {
    VelocitySolver s({2, pb}, {1.0, 1.0}, Eigen::VectorXd::Ones(1), Eigen::VectorXd::Constant(1, 1e300), undamped(),
                     {0, 1});
    Eigen::VectorXd qdot(1);
    const SolveReport r = s.solve(A, b, nullptr, lo, hi, rlo, rhi, qdot);
    if (pb == 1) {
      EXPECT_NEAR(qdot[0], 0.3, 1e-12);
      EXPECT_EQ(r.inequalities_active, 1);
      EXPECT_TRUE(r.scaled);
      EXPECT_EQ(r.scaled_level, 2);
      EXPECT_NEAR(r.scale, 0.3, 1e-12);
    } else {
      EXPECT_NEAR(qdot[0], 1.0, 1e-12);
      EXPECT_EQ(r.status, SolverStatus::Degraded);  // the inequality level is not achieved
    }
  }
}

TEST(SolverInequalities, NaNOrCrossedRowBoundsFail) {
  InequalityProblem q;
  std::mt19937 rng(2);
  q = randomInequalityProblem(rng, 5, 2, 8, 0.4);
  VelocitySolver s = makeInequalitySolver(q, SolverOptions{});
  Eigen::VectorXd qdot(q.p.n);
  Eigen::VectorXd rlo = q.rlo;
  rlo[q.p.A.rows()] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(s.solve(q.A, q.b, nullptr, q.p.lo, q.p.hi, rlo, q.rhi, qdot).status, SolverStatus::Failed);
  rlo[q.p.A.rows()] = q.rhi[q.p.A.rows()] + 1.0;
  EXPECT_EQ(s.solve(q.A, q.b, nullptr, q.p.lo, q.p.hi, rlo, q.rhi, qdot).status, SolverStatus::Failed);
  EXPECT_TRUE(qdot.isZero());
}

TEST(SolverInequalities, TheSolveWithInequalitiesDoesNotAllocate) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    InequalityProblem q = randomInequalityProblem(rng, 7, 3, 10, 0.2);
    VelocitySolver s = makeInequalitySolver(q, SolverOptions{});
    Eigen::VectorXd qdot(q.p.n);
    (void)s.solve(q.A, q.b, nullptr, q.p.lo, q.p.hi, q.rlo, q.rhi, qdot);
    AllocationGuard g;
    for (int k = 0; k < 5; ++k) (void)s.solve(q.A, q.b, nullptr, q.p.lo, q.p.hi, q.rlo, q.rhi, qdot);
    EXPECT_EQ(g.count(), 0u) << "trial " << trial;
  }
}

}  // namespace
}  // namespace itasc::test
