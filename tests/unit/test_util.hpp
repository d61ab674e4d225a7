#pragma once
// Test helpers: readable matrix comparison, seeded random numbers, KDL bridges.

#include <gtest/gtest.h>

#include <random>
#include <sstream>

#include <Eigen/Core>

#include "itasc/kinematics/robot.hpp"

namespace itasc::test {

/// Compares two matrices entry-wise; on failure prints both and their difference.
template <typename A, typename B>
::testing::AssertionResult matrixNear(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b, double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols())
    return ::testing::AssertionFailure() << "size " << a.rows() << "x" << a.cols() << " vs " << b.rows() << "x"
                                         << b.cols();
  const double err = (a - b).cwiseAbs().maxCoeff();
  if (err <= tol && a.allFinite() && b.allFinite()) return ::testing::AssertionSuccess();
  std::ostringstream s;
  s.precision(15);
  s << "max |a - b| = " << err << " > " << tol << "\na =\n" << a << "\nb =\n" << b << "\na - b =\n" << (a - b);
  return ::testing::AssertionFailure() << s.str();
}

/// A configuration drawn uniformly within the joint limits (continuous joints: [-pi, pi]).
inline Eigen::VectorXd randomConfiguration(const Robot& robot, std::mt19937& rng) {
  Eigen::VectorXd q(robot.numJoints());
  for (int i = 0; i < robot.numJoints(); ++i) {
    const JointLimits& l = robot.joints()[static_cast<std::size_t>(i)].limits;
    const double lo = l.bounded ? l.lower : -M_PI, hi = l.bounded ? l.upper : M_PI;
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

/// An m x n matrix of independent standard normal entries.
inline Eigen::MatrixXd gaussianMatrix(int m, int n, std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  Eigen::MatrixXd A(m, n);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = g(rng);
  return A;
}

inline std::string sourceDir() { return ITASC_SOURCE_DIR; }

/// The number of random problems of an exhaustive cross-check (an enumeration of active sets,
/// exponential in the problem's size): all of them in the README's test command, a quarter in
/// the sanitizer build (ITASC_SANITIZED, .ci/run), where the enumeration runs 10 to 20 times
/// slower and checks memory and undefined behaviour, not the statistics.
inline int exhaustiveTrials(int n) {
#if ITASC_SANITIZED
  return n / 4;
#else
  return n;
#endif
}

}  // namespace itasc::test
