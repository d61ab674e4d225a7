// The velocity solver's active-row mask and its normal form (levels with more rows than
// joints), against an independent reference: the prioritised damped least squares of
// velocity_solver.hpp written out with Eigen's JacobiSVD on the active rows only.
#include <gtest/gtest.h>

#include <Eigen/SVD>

#include "alloc_counter.hpp"
#include "itasc/solver/velocity_solver.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

Eigen::MatrixXd gaussian(int m, int n, std::mt19937& rng) { return gaussianMatrix(m, n, rng); }

struct Reference {
  Eigen::VectorXd qdot;
  double sigma_min = 1e300;  // over the levels
  bool damped = false;
};

// The header's algorithm from the SVD: per level (active rows only), A~ = A^ N with
// A^ = W_y^1/2 A W_q^-1/2, r = b^ - A^ x; over the min(m, dof) largest singular values above
// the rank tolerance, x += v s / (s^2 + lambda^2) u^T r and N -= v v^T.
Reference referenceSolve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::vector<int>& prio,
                         const std::vector<double>& w, const Eigen::VectorXd& wq, const std::vector<std::uint8_t>& active,
                         const SolverOptions& o) {
  const int n = static_cast<int>(A.cols());
  Reference ref;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd N = Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd isq = wq.cwiseSqrt().cwiseInverse();
  int dof = n;
  std::vector<int> levels(prio);
  std::sort(levels.begin(), levels.end());
  levels.erase(std::unique(levels.begin(), levels.end()), levels.end());
  for (int p : levels) {
    std::vector<int> rows;
    for (std::size_t i = 0; i < prio.size(); ++i)
      if (prio[i] == p && active[i]) rows.push_back(static_cast<int>(i));
    const int m = static_cast<int>(rows.size());
    if (m == 0) continue;
    Eigen::MatrixXd Ah(m, n);
    Eigen::VectorXd bh(m);
    for (int i = 0; i < m; ++i) {
      const double sw = std::sqrt(w[static_cast<std::size_t>(rows[static_cast<std::size_t>(i)])]);
      Ah.row(i) = sw * A.row(rows[static_cast<std::size_t>(i)]).cwiseProduct(isq.transpose());
      bh[i] = sw * b[rows[static_cast<std::size_t>(i)]];
    }
    const Eigen::MatrixXd At = Ah * N;
    const Eigen::VectorXd r = bh - Ah * x;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(At, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::VectorXd s = svd.singularValues();  // descending
    const int meaningful = std::min(m, dof);
    const double smin = s[meaningful - 1];
    double l2 = 0;
    if (smin < o.damping_threshold) {
      const double ratio = smin / o.damping_threshold;
      l2 = o.max_damping * o.max_damping * (1 - ratio * ratio);
      ref.damped = ref.damped || l2 > 0;
    }
    ref.sigma_min = std::min(ref.sigma_min, smin);
    const double zero2 = std::max(o.rank_tolerance * o.rank_tolerance, 64 * 2.2e-16 * s[0] * s[0]);
    int rank = 0;
    Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd dx = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < meaningful; ++i) {
      if (!(s[i] * s[i] > zero2)) continue;
      ++rank;
      dx += svd.matrixV().col(i) * (s[i] / (s[i] * s[i] + l2)) * svd.matrixU().col(i).dot(r);
      P += svd.matrixV().col(i) * svd.matrixV().col(i).transpose();
    }
    x += dx;
    N -= P;
    dof -= rank;
  }
  ref.qdot = isq.cwiseProduct(x);
  return ref;
}

// Random problems of one to three levels on 6 and 7 joints, levels with fewer and with more
// rows than joints (the normal form), damped and not, and random masks: the solver equals the
// SVD reference on the active rows, with and without the Cholesky fast path.
TEST(SolverActiveRows, MaskedSolvesEqualTheSvdReferenceOfTheActiveRows) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.5, 2.0);
  std::bernoulli_distribution keep(0.7);
  const std::vector<std::vector<int>> shapes = {
      {1, 1, 1, 1}, {1, 1, 2, 2, 2}, {1, 2, 2, 3, 3, 3, 3}, {1, 1, 1, 1, 1, 1, 1, 1, 1}, {1, 1, 2, 2, 2, 2, 2, 2, 2, 2, 2}};
  int compared = 0, masked = 0, normal_form = 0, damped = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const int n = 6 + trial % 2;
    const std::vector<int>& prio = shapes[static_cast<std::size_t>(trial % shapes.size())];
    const int m = static_cast<int>(prio.size());
    std::vector<double> w(static_cast<std::size_t>(m));
    for (double& x : w) x = u(rng);
    Eigen::VectorXd wq(n);
    for (int i = 0; i < n; ++i) wq[i] = u(rng);
    Eigen::MatrixXd A = gaussian(m, n, rng);
    // Rows 0 and 1 nearly parallel in some trials: level 1's sigma_min across the threshold.
    if (trial % 3 == 0) A.row(1) = A.row(0) + std::pow(10.0, -1.0 - 2.0 * (trial % 7) / 6.0) * gaussian(1, n, rng);
    const Eigen::VectorXd b = gaussian(m, 1, rng);
    std::vector<std::uint8_t> active(static_cast<std::size_t>(m), 1);
    if (trial % 4 != 0)
      for (auto& a : active) a = keep(rng);
    for (bool fast : {true, false}) {
      SolverOptions o;
      o.cholesky_fast_path = fast;
      VelocitySolver s(prio, w, wq, Eigen::VectorXd::Constant(n, 1e300), o);
      Eigen::VectorXd qdot(n);
      const SolveReport rep = s.solve(A, b, active.data(), qdot);
      const Reference ref = referenceSolve(A, b, prio, w, wq, active, o);
      if (ref.sigma_min == 1e300) {  // nothing active: no motion
        EXPECT_EQ(qdot.cwiseAbs().maxCoeff(), 0.0);
        continue;
      }
      EXPECT_EQ(rep.damped, ref.damped) << "trial " << trial;
      if (!rep.sigma_min_bounded) {
        EXPECT_NEAR(rep.sigma_min, ref.sigma_min, 1e-12 * (1 + A.norm())) << "trial " << trial;
      }
      // Both are backward stable: they agree to rounding amplified by the conditioning.
      const double amplification = std::max(1.0, 1.0 / (ref.sigma_min * ref.sigma_min));
      EXPECT_LT((qdot - ref.qdot).cwiseAbs().maxCoeff(), 1e-12 * amplification * (1 + ref.qdot.cwiseAbs().maxCoeff()))
          << "trial " << trial << " fast path " << fast << " sigma_min " << ref.sigma_min;
      ++compared;
      damped += ref.damped;
    }
    masked += std::count(active.begin(), active.end(), 0) > 0;
    std::map<int, int> per_level;
    for (int i = 0; i < m; ++i) per_level[prio[static_cast<std::size_t>(i)]] += active[static_cast<std::size_t>(i)];
    for (const auto& [p, k] : per_level) normal_form += k > n;
  }
  EXPECT_GT(compared, 1800);
  EXPECT_GT(masked, 600);      // most trials drop some rows
  EXPECT_GT(normal_form, 50);  // levels with more active rows than joints
  EXPECT_GT(damped, 50);
}

// A dropped row does not damp its level: two nearly parallel rows damp the level; with one of
// them inactive the level is solved exactly, equal to the minimum-norm solution of the others.
TEST(SolverActiveRows, ADroppedRowDoesNotDampItsLevel) {
  std::mt19937 rng(9);
  const int n = 6;
  Eigen::MatrixXd A = gaussian(3, n, rng);
  A.row(1) = A.row(0) + 1e-4 * gaussian(1, n, rng);
  const Eigen::VectorXd b = gaussian(3, 1, rng);
  VelocitySolver s({1, 1, 1}, {1, 1, 1}, Eigen::VectorXd::Ones(n), Eigen::VectorXd::Constant(n, 1e300), SolverOptions{});
  Eigen::VectorXd all(n), dropped(n);
  const SolveReport r_all = s.solve(A, b, all);
  const std::vector<std::uint8_t> active = {1, 0, 1};
  const SolveReport r_dropped = s.solve(A, b, active.data(), dropped);
  EXPECT_TRUE(r_all.damped);
  EXPECT_FALSE(r_dropped.damped);
  EXPECT_EQ(r_dropped.status, SolverStatus::Ok);
  Eigen::MatrixXd A2(2, n);
  A2 << A.row(0), A.row(2);
  const Eigen::Vector2d b2(b[0], b[2]);
  const Eigen::VectorXd ref = A2.transpose() * (A2 * A2.transpose()).ldlt().solve(b2);
  EXPECT_TRUE(matrixNear(dropped, ref, 1e-12));
  EXPECT_TRUE(matrixNear(A2 * dropped, b2, 1e-12));
}

// A whole level dropped: the next level acts as the first (full null space).
TEST(SolverActiveRows, ADroppedLevelLeavesTheNextTheWholeSpace) {
  std::mt19937 rng(4);
  const int n = 6;
  const Eigen::MatrixXd A = gaussian(5, n, rng);
  const Eigen::VectorXd b = gaussian(5, 1, rng);
  VelocitySolver s({1, 1, 1, 2, 2}, std::vector<double>(5, 1.0), Eigen::VectorXd::Ones(n),
                   Eigen::VectorXd::Constant(n, 1e300), SolverOptions{});
  const std::vector<std::uint8_t> active = {0, 0, 0, 1, 1};
  Eigen::VectorXd qdot(n);
  const SolveReport r = s.solve(A, b, active.data(), qdot);
  const Eigen::MatrixXd A2 = A.bottomRows(2);
  const Eigen::VectorXd ref = A2.transpose() * (A2 * A2.transpose()).ldlt().solve(b.tail(2));
  EXPECT_EQ(r.status, SolverStatus::Ok);
  EXPECT_TRUE(matrixNear(qdot, ref, 1e-12));
}

// No solve allocates, the first one included, whatever the mask: levels under and over the
// joint count, fast path and eigen path (a workspace resized on first use would allocate).
TEST(SolverActiveRows, NoSolveAllocatesFromTheFirstOn) {
  std::mt19937 rng(12);
  const int n = 7;
  const std::vector<int> prio = {1, 1, 1, 2, 2, 2, 2, 2, 2, 2, 2, 2};
  const Eigen::MatrixXd A = gaussian(12, n, rng);
  const Eigen::VectorXd b = gaussian(12, 1, rng);
  for (bool fast : {true, false}) {
    SolverOptions o;
    o.cholesky_fast_path = fast;
    VelocitySolver s(prio, std::vector<double>(12, 1.0), Eigen::VectorXd::Ones(n), Eigen::VectorXd::Constant(n, 1e300), o);
    Eigen::VectorXd qdot(n);
    std::vector<std::uint8_t> active(12, 1);
    AllocationGuard guard;
    (void)s.solve(A, b, qdot);
    for (int k = 0; k < 50; ++k) {
      for (std::size_t i = 0; i < active.size(); ++i) active[i] = static_cast<std::uint8_t>((k >> (i % 5)) & 1);
      (void)s.solve(A, b, active.data(), qdot);
    }
    guard.release();
    EXPECT_EQ(guard.count(), 0u) << "fast path " << fast;
  }
}

// Wrong sizes fail safe (zero command), they do not read out of bounds.
TEST(SolverActiveRows, WrongSizesFailSafe) {
  VelocitySolver s({1, 1}, {1, 1}, Eigen::VectorXd::Ones(6), Eigen::VectorXd::Constant(6, 1e300), SolverOptions{});
  Eigen::VectorXd qdot = Eigen::VectorXd::Ones(6);
  EXPECT_EQ(s.solve(Eigen::MatrixXd::Ones(3, 6), Eigen::VectorXd::Ones(3), qdot).status, SolverStatus::Failed);
  EXPECT_EQ(qdot.cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace
}  // namespace itasc::test
