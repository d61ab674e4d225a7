// The velocity solver against closed forms and an SVD reference (eq. 21-25, MATH.md).
#include <gtest/gtest.h>

#include <Eigen/SVD>

#include <Eigen/Eigenvalues>

#include "itasc/solver/symmetric_eigen.hpp"
#include "itasc/solver/velocity_solver.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

Eigen::MatrixXd randomMatrix(int m, int n, std::mt19937& rng) { return gaussianMatrix(m, n, rng); }
Eigen::VectorXd randomVector(int m, std::mt19937& rng) { return randomMatrix(m, 1, rng); }
Eigen::VectorXd unlimited(int n) { return Eigen::VectorXd::Constant(n, 1e300); }
SolverOptions noDamping() {
  SolverOptions o;
  o.damping_threshold = 0;
  return o;
}

// The Jacobi eigen-decomposition against Eigen's SelfAdjointEigenSolver, cold and warm started
// (from the eigenvectors of a nearby matrix, from a rough basis, and from garbage).
TEST(SymmetricEigen, ColdAndWarmStartedMatchEigensSolver) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 300; ++trial) {
    const int m = 1 + trial % 8;
    const Eigen::MatrixXd X = randomMatrix(m, m + 2, rng);
    const Eigen::MatrixXd G = X * X.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> ref(G);
    const double scale = std::max(1.0, ref.eigenvalues().cwiseAbs().maxCoeff());
    Eigen::MatrixXd near = G + 1e-3 * Eigen::MatrixXd(randomMatrix(m, m, rng)).selfadjointView<Eigen::Upper>().toDenseMatrix();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> near_ref(near);
    std::vector<Eigen::MatrixXd> starts = {near_ref.eigenvectors(), Eigen::MatrixXd::Identity(m, m) + 0.3 * randomMatrix(m, m, rng),
                                           Eigen::MatrixXd::Zero(m, m)};
    for (std::size_t k = 0; k <= starts.size(); ++k) {
      Eigen::MatrixXd A = G, V(m, m), W(m, m);
      Eigen::VectorXd ev(m);
      const bool warm = k < starts.size();
      if (warm) {
        V = starts[k];
        (void)symmetricEigenWarm(A, ev, V, W);
      } else {
        (void)symmetricEigen(A, ev, V);
      }
      EXPECT_LT((ev - ref.eigenvalues()).cwiseAbs().maxCoeff(), 1e-13 * scale) << "trial " << trial << " start " << k;
      EXPECT_LT((V.transpose() * V - Eigen::MatrixXd::Identity(m, m)).cwiseAbs().maxCoeff(), 1e-13);
      EXPECT_LT((V * ev.asDiagonal() * V.transpose() - G).cwiseAbs().maxCoeff(), 1e-13 * scale);
    }
  }
}

// The warm start changes the work, not the result: a solver stepped along a slowly varying A
// (warm) gives the qdot of a fresh solver (cold) at every step, damped or not.
TEST(VelocitySolver, WarmStartedSolvesEqualColdOnes) {
  std::mt19937 rng(3);
  const int n = 6, m = 4;
  const Eigen::MatrixXd A0 = randomMatrix(m, n, rng), dA = randomMatrix(m, n, rng);
  const Eigen::VectorXd b = randomVector(m, rng), wq = Eigen::VectorXd::Constant(n, 1.0);
  SolverOptions opt;
  opt.cholesky_fast_path = false;  // the eigen-decomposition on every level, so its warm start
  const std::vector<int> prio = {1, 1, 2, 2};
  const std::vector<double> w(4, 1.0);
  VelocitySolver stepped(prio, w, wq, unlimited(n), opt);
  Eigen::VectorXd q1(n), q2(n);
  bool damped = false, undamped = false;
  for (int k = 0; k < 400; ++k) {
    // Row 3 swings towards row 2 and back: sigma_min of level 2 crosses the damping threshold.
    Eigen::MatrixXd A = A0 + 1e-3 * std::sin(0.05 * k) * dA;
    A.row(3) = A.row(2) + (0.012 + 0.011 * std::sin(0.03 * k)) * dA.row(0);
    const SolveReport r1 = stepped.solve(A, b, q1);
    VelocitySolver fresh(prio, w, wq, unlimited(n), opt);
    const SolveReport r2 = fresh.solve(A, b, q2);
    damped = damped || r1.damped;
    undamped = undamped || !r1.damped;
    EXPECT_EQ(r1.damped, r2.damped);
    // sigma_min^2 is an eigenvalue of A A^T: both are accurate to rounding relative to |A|^2.
    EXPECT_NEAR(r1.sigma_min * r1.sigma_min, r2.sigma_min * r2.sigma_min, 1e-14 * A.squaredNorm());
    // Rounding (1e-16) in the eigen-decomposition reaches qdot amplified by about 1 / sigma_min^2
    // (through the eigenvectors and through the damping, a function of sigma_min): both
    // solves are that accurate, so they agree to it.
    const double amplification = std::max(1.0, 1.0 / (r2.sigma_min * r2.sigma_min));
    EXPECT_LT((q1 - q2).cwiseAbs().maxCoeff(), 1e-13 * amplification * (1 + q2.cwiseAbs().maxCoeff()))
        << "step " << k << ", sigma_min " << r2.sigma_min;
  }
  EXPECT_TRUE(damped);
  EXPECT_TRUE(undamped);
}

// The Cholesky fast path changes the work, not the result: with and without it, the same qdot,
// the same damping decision and the same null-space projector, on problems from well
// conditioned to just below the damping threshold, with one, two and three priority levels,
// under- and over-constrained levels, and weights.
TEST(VelocitySolver, CholeskyFastPathEqualsTheEigenDecomposition) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.5, 2.0);
  const int n = 6;
  const std::vector<std::vector<int>> priorities = {{1, 1, 1, 1}, {1, 1, 2, 2}, {1, 2, 2, 3, 3, 3, 3}, {1, 1, 1, 1, 1, 1, 1}};
  int fast = 0, decomposed = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const std::vector<int>& prio = priorities[static_cast<std::size_t>(trial % 4)];
    const int m = static_cast<int>(prio.size());
    std::vector<double> w(static_cast<std::size_t>(m));
    for (double& x : w) x = u(rng);
    Eigen::VectorXd wq(n);
    for (int i = 0; i < n; ++i) wq[i] = u(rng);
    Eigen::MatrixXd A = randomMatrix(m, n, rng);
    // Rows 0 and 1 close to parallel: sigma_min of level 1 from 0.1 to 0.001, across the
    // threshold 0.02 (or, for the first kind, m = 4 rows in one level, the same).
    const double gap = std::pow(10.0, -1.0 - 2.0 * (trial % 50) / 49.0);
    A.row(1) = A.row(0) + gap * randomMatrix(1, n, rng);
    const Eigen::VectorXd b = randomVector(m, rng);
    SolverOptions on, off;
    off.cholesky_fast_path = false;
    VelocitySolver s_on(prio, w, wq, unlimited(n), on), s_off(prio, w, wq, unlimited(n), off);
    Eigen::VectorXd q_on(n), q_off(n);
    const SolveReport r_on = s_on.solve(A, b, q_on), r_off = s_off.solve(A, b, q_off);
    (r_on.sigma_min_bounded ? fast : decomposed)++;
    EXPECT_FALSE(r_off.sigma_min_bounded);
    EXPECT_EQ(r_on.damped, r_off.damped) << "trial " << trial;
    EXPECT_EQ(r_on.level_not_achieved, r_off.level_not_achieved) << "trial " << trial;
    EXPECT_LE(r_on.sigma_min, std::max(r_off.sigma_min, on.damping_threshold) * (1 + 1e-12));
    // Both are backward stable: they agree to rounding amplified by the conditioning.
    const double amplification = std::max(1.0, 1.0 / (r_off.sigma_min * r_off.sigma_min));
    EXPECT_LT((q_on - q_off).cwiseAbs().maxCoeff(), 1e-13 * amplification * (1 + q_off.cwiseAbs().maxCoeff()))
        << "trial " << trial << ", sigma_min " << r_off.sigma_min;
    EXPECT_LT((s_on.nullSpaceProjector() - s_off.nullSpaceProjector()).cwiseAbs().maxCoeff(), 1e-13 * amplification)
        << "trial " << trial;
  }
  EXPECT_GT(fast, 100);  // both paths taken often
  EXPECT_GT(decomposed, 100);
}

// Under-constrained: the minimum-W_q-norm exact solution W^-1 A^T (A W^-1 A^T)^-1 b.
TEST(VelocitySolver, UnderConstrainedEqualsWeightedMinimumNormSolution) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 6 + trial % 4, m = 2 + trial % 4;
    const Eigen::MatrixXd A = randomMatrix(m, n, rng);
    const Eigen::VectorXd b = randomVector(m, rng);
    Eigen::VectorXd wq = randomVector(n, rng).cwiseAbs().array() + 0.1;
    VelocitySolver s(std::vector<int>(static_cast<std::size_t>(m), 1), std::vector<double>(static_cast<std::size_t>(m), 1.0), wq,
                     unlimited(n), noDamping());
    Eigen::VectorXd qdot(n);
    const SolveReport r = s.solve(A, b, qdot);
    const Eigen::MatrixXd Wi = wq.cwiseInverse().asDiagonal();
    const Eigen::VectorXd ref = Wi * A.transpose() * (A * Wi * A.transpose()).ldlt().solve(b);
    EXPECT_EQ(r.status, SolverStatus::Ok);
    EXPECT_TRUE(matrixNear(qdot, ref, 1e-9)) << "trial " << trial;
    EXPECT_TRUE(matrixNear(A * qdot, b, 1e-9));
  }
}

// Over-constrained: the weighted least-squares solution (A^T W_y A)^-1 A^T W_y b.
TEST(VelocitySolver, OverConstrainedEqualsClosedFormWeightedLeastSquares) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 6, m = 7 + trial % 5;
    const Eigen::MatrixXd A = randomMatrix(m, n, rng);
    const Eigen::VectorXd b = randomVector(m, rng);
    std::vector<double> w;
    for (int i = 0; i < m; ++i) w.push_back(std::uniform_real_distribution<double>(0.1, 100)(rng));
    VelocitySolver s(std::vector<int>(static_cast<std::size_t>(m), 1), w, Eigen::VectorXd::Ones(n), unlimited(n), noDamping());
    Eigen::VectorXd qdot(n);
    const SolveReport r = s.solve(A, b, qdot);
    const Eigen::MatrixXd W = Eigen::Map<const Eigen::VectorXd>(w.data(), m).asDiagonal();
    const Eigen::VectorXd ref = (A.transpose() * W * A).ldlt().solve(A.transpose() * W * b);
    EXPECT_TRUE(matrixNear(qdot, ref, 1e-8)) << "trial " << trial;
    EXPECT_EQ(r.status, SolverStatus::Degraded);  // an over-constrained level is not achievable
    EXPECT_TRUE(r.level_not_achieved);
  }
}

// Damped least squares equals the SVD form V diag(s / (s^2 + lambda^2)) U^T b.
TEST(VelocitySolver, DampingMatchesTheSvdReferenceAndPhasesInSmoothly) {
  std::mt19937 rng(3);
  SolverOptions o;
  o.damping_threshold = 0.5;
  o.max_damping = 0.2;
  const int m = 4, n = 6;
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::MatrixXd A = randomMatrix(m, n, rng);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
    Eigen::VectorXd sv = svd.singularValues();
    sv[m - 1] = 0.5 * (trial / 100.0);  // from singular to the threshold
    A = svd.matrixU() * sv.asDiagonal() * svd.matrixV().transpose();
    const Eigen::VectorXd b = randomVector(m, rng);
    VelocitySolver s({1, 1, 1, 1}, {1, 1, 1, 1}, Eigen::VectorXd::Ones(n), unlimited(n), o);
    Eigen::VectorXd qdot(n);
    const SolveReport r = s.solve(A, b, qdot);
    const double ratio = sv[m - 1] / o.damping_threshold;
    const double l2 = o.max_damping * o.max_damping * (1 - ratio * ratio);
    Eigen::VectorXd f(m);
    for (int i = 0; i < m; ++i) f[i] = sv[i] / (sv[i] * sv[i] + l2);
    const Eigen::VectorXd ref = svd.matrixV() * f.asDiagonal() * svd.matrixU().transpose() * b;
    EXPECT_TRUE(matrixNear(qdot, ref, 1e-9)) << "trial " << trial;
    EXPECT_NEAR(r.sigma_min, sv[m - 1], 1e-7);  // sqrt of an eigenvalue: ~sqrt(eps) absolute
    EXPECT_EQ(r.damped, l2 > 0);
    EXPECT_LE(qdot.norm(), b.norm() / (2 * std::sqrt(l2)) * (1 + 1e-9) + (l2 > 0 ? 0 : 1e300));
  }
}

// Strict priorities: a conflicting lower level never disturbs a higher one.
TEST(VelocitySolver, LowerPriorityDoesNotDisturbHigherAndUsesTheNullSpace) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 7, m1 = 3, m2 = 2 + trial % 5;  // level 2 may ask more than the 4 free DOF
    const Eigen::MatrixXd A1 = randomMatrix(m1, n, rng), A2 = randomMatrix(m2, n, rng);
    const Eigen::VectorXd b1 = randomVector(m1, rng), b2 = randomVector(m2, rng);
    Eigen::MatrixXd A(m1 + m2, n);
    A << A1, A2;
    Eigen::VectorXd b(m1 + m2);
    b << b1, b2;
    std::vector<int> prio(static_cast<std::size_t>(m1), 1);
    prio.insert(prio.end(), static_cast<std::size_t>(m2), 2);
    VelocitySolver two(prio, std::vector<double>(prio.size(), 1.0), Eigen::VectorXd::Ones(n), unlimited(n), noDamping());
    VelocitySolver one(std::vector<int>(static_cast<std::size_t>(m1), 1), std::vector<double>(static_cast<std::size_t>(m1), 1.0),
                       Eigen::VectorXd::Ones(n), unlimited(n), noDamping());
    Eigen::VectorXd q2(n), q1(n);
    (void)two.solve(A, b, q2);
    (void)one.solve(A1, b1, q1);
    EXPECT_LT((A1 * q2 - A1 * q1).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
    // Reference: q2 = q1 + N1 (A2 N1)^+ (b2 - A2 q1) with an SVD pseudoinverse.
    const Eigen::MatrixXd N1 = Eigen::MatrixXd::Identity(n, n) - A1.completeOrthogonalDecomposition().pseudoInverse() * A1;
    const Eigen::MatrixXd A2N1 = A2 * N1;
    const Eigen::VectorXd ref = q1 + A2N1.completeOrthogonalDecomposition().pseudoInverse() * (b2 - A2 * q1);
    EXPECT_TRUE(matrixNear(q2, ref, 1e-8)) << "trial " << trial;
  }
}

TEST(VelocitySolver, VelocityLimitsScaleTheWholeCommandByOneExactFactor) {
  std::mt19937 rng(5);
  const int m = 3, n = 6;
  const Eigen::MatrixXd A = randomMatrix(m, n, rng);
  const Eigen::VectorXd b = 100 * randomVector(m, rng);
  Eigen::VectorXd vmax = Eigen::VectorXd::Constant(n, 0.5);
  VelocitySolver free({1, 1, 1}, {1, 1, 1}, Eigen::VectorXd::Ones(n), unlimited(n), noDamping());
  VelocitySolver limited({1, 1, 1}, {1, 1, 1}, Eigen::VectorXd::Ones(n), vmax, noDamping());
  Eigen::VectorXd qf(n), ql(n);
  (void)free.solve(A, b, qf);
  const SolveReport r = limited.solve(A, b, ql);
  const double s = (vmax.array() / qf.array().abs()).minCoeff();
  ASSERT_LT(s, 1.0);
  EXPECT_TRUE(r.scaled);
  EXPECT_NEAR(r.scale, s, 1e-15);
  EXPECT_TRUE(matrixNear(ql, s * qf, 1e-12));
  EXPECT_NEAR(ql.cwiseAbs().maxCoeff(), 0.5, 1e-12);
  EXPECT_EQ(r.status, SolverStatus::Degraded);
}

TEST(VelocitySolver, NonFiniteInputFailsWithAZeroCommand) {
  const int n = 6;
  VelocitySolver s({1}, {1}, Eigen::VectorXd::Ones(n), unlimited(n), SolverOptions{});
  Eigen::MatrixXd A = Eigen::MatrixXd::Ones(1, n);
  Eigen::VectorXd b(1), qdot = Eigen::VectorXd::Ones(n);
  b[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(s.solve(A, b, qdot).status, SolverStatus::Failed);
  EXPECT_TRUE(matrixNear(qdot, Eigen::VectorXd::Zero(n), 0.0));
  b[0] = 1;
  A(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(s.solve(A, b, qdot).status, SolverStatus::Failed);
}

TEST(VelocitySolver, SweepThroughASingularityKeepsQdotBoundedAndContinuous) {
  // The second singular value of A passes through zero: qdot stays bounded by |b| / threshold
  // (the undamped peak at sigma = threshold) and is Lipschitz in sigma (halving the sweep step
  // halves the largest jump), while the status reports the damping.
  SolverOptions o;  // defaults: damping on
  const double b1 = 0.1;
  auto sweep = [&](double step, double& worst, double& worst_jump, bool& degraded_seen) {
    VelocitySolver s({1, 1}, {1, 1}, Eigen::VectorXd::Ones(3), unlimited(3), o);
    Eigen::VectorXd qdot(3), prev(3);
    worst = worst_jump = 0;
    degraded_seen = false;
    const int K = static_cast<int>(0.1 / step);
    for (int k = -K; k <= K; ++k) {
      Eigen::MatrixXd A(2, 3);
      A << 1, 0, 0, 0, k * step, 0;
      Eigen::VectorXd b(2);
      b << b1, b1;
      const SolveReport r = s.solve(A, b, qdot);
      degraded_seen |= r.status == SolverStatus::Degraded && r.damped;
      worst = std::max(worst, std::abs(qdot[1]));
      if (k > -K) worst_jump = std::max(worst_jump, std::abs(qdot[1] - prev[1]));
      prev = qdot;
    }
  };
  double w1, j1, w2, j2;
  bool d1, d2;
  sweep(1e-4, w1, j1, d1);
  sweep(5e-5, w2, j2, d2);
  EXPECT_TRUE(d1);
  EXPECT_LE(w1, b1 / o.damping_threshold * (1 + 1e-9));
  EXPECT_LE(w2, b1 / o.damping_threshold * (1 + 1e-9));
  EXPECT_LT(j2, 0.6 * j1);
}

}  // namespace
}  // namespace itasc::test
