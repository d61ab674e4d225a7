// The hot loop's small Cholesky kernels (include/itasc/solver/cholesky.hpp): their fused and
// interleaved forms against the plain sequential ones, to the bit, and against Eigen's LLT.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "itasc/solver/cholesky.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

// A symmetric positive definite m x m matrix with eigenvalues spread over a few decades.
Eigen::MatrixXd spd(int m, std::mt19937& rng) {
  const Eigen::MatrixXd X = gaussianMatrix(m, m + 2, rng);
  return X * X.transpose() + 1e-3 * Eigen::MatrixXd::Identity(m, m);
}

// The sequential reference: G - t I factored (the test), then G (the factor).
bool aboveShiftSequential(const Eigen::MatrixXd& G, Eigen::MatrixXd& F, double t) {
  F = G;
  F.diagonal().array() -= t;
  if (!choleskyInPlace(F)) return false;
  F = G;
  return choleskyInPlace(F);
}

bool lowerEqual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  for (Eigen::Index j = 0; j < A.cols(); ++j)
    for (Eigen::Index i = j; i < A.rows(); ++i)
      if (A(i, j) != B(i, j)) return false;  // to the bit
  return true;
}

// The fused shifted test (up to 8 x 8) and the sequential one beyond: the same decision and the
// same factor, to the bit, with shifts on both sides of the smallest eigenvalue.
TEST(Cholesky, AboveShiftEqualsTheSequentialFactorisations) {
  std::mt19937 rng(11);
  int accepted = 0, refused = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int m = 1 + trial % 10;
    const Eigen::MatrixXd G = spd(m, rng);
    const double lmin = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(G).eigenvalues()[0];
    const double t = lmin * (trial % 2 ? 0.999 : 1.001);
    Eigen::MatrixXd F(m, m), R(m, m);
    const bool got = choleskyAboveShift(G, F, t), want = aboveShiftSequential(G, R, t);
    ASSERT_EQ(got, want) << "m = " << m << ", trial " << trial;
    ASSERT_EQ(got, t < lmin) << "m = " << m << ", trial " << trial;
    if (!got) {
      ++refused;
      continue;
    }
    ++accepted;
    ASSERT_TRUE(lowerEqual(F, R)) << "m = " << m << ", trial " << trial;
    const Eigen::MatrixXd L = Eigen::LLT<Eigen::MatrixXd>(G).matrixL();
    EXPECT_LT((F.triangularView<Eigen::Lower>().toDenseMatrix() - L).norm(), 1e-12 * (1.0 + G.norm()));
  }
  EXPECT_GT(accepted, 900);
  EXPECT_GT(refused, 900);
}

// Forward substitution on several columns at once equals it column by column, to the bit; and
// choleskySolve2 equals forward then backward substitution of each vector, to the bit, also
// with a zero pivot (a dependent row left out: that entry 0), and solves G x = y where G is
// positive definite (against Eigen's LLT).
TEST(Cholesky, InterleavedSubstitutionsEqualTheSingleOnes) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 1000; ++trial) {
    const int m = 1 + trial % 9, cols = 1 + trial % 4;
    const Eigen::MatrixXd G = spd(m, rng);
    Eigen::MatrixXd L = G;
    ASSERT_TRUE(choleskyInPlace(L));
    const bool zero_pivot = trial % 3 == 0 && m > 1;
    const int z = zero_pivot ? static_cast<int>(trial % m) : -1;
    if (zero_pivot) L.col(z).tail(m - z).setZero();
    const Eigen::MatrixXd Y = gaussianMatrix(m, cols, rng);
    Eigen::MatrixXd Ymany = Y;
    forwardSubstitute(L, Ymany);
    for (int c = 0; c < cols; ++c) {
      Eigen::VectorXd y = Y.col(c);
      forwardSubstitute(L, y);
      ASSERT_TRUE((y.array() == Ymany.col(c).array()).all()) << "trial " << trial;
    }
    Eigen::VectorXd a = Y.col(0), b = gaussianMatrix(m, 1, rng), a1 = a, b1 = b;
    choleskySolve2(L, a, b);
    forwardSubstitute(L, a1);
    backwardSubstitute(L, a1);
    forwardSubstitute(L, b1);
    backwardSubstitute(L, b1);
    ASSERT_TRUE((a.array() == a1.array()).all() && (b.array() == b1.array()).all()) << "trial " << trial;
    if (zero_pivot) {
      EXPECT_EQ(a[z], 0.0);
      continue;
    }
    const Eigen::VectorXd x = Eigen::LLT<Eigen::MatrixXd>(G).solve(Y.col(0));
    EXPECT_LT((a - x).norm(), 1e-9 * (1.0 + x.norm())) << "trial " << trial;
  }
}

}  // namespace
}  // namespace itasc::test
