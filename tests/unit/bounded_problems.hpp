#pragma once
// Random prioritised problems under a joint-velocity box, for the bounded solve's tests
// (test_solver_bounds.cpp, test_solver_inequalities.cpp).
#include <random>
#include <vector>

#include <Eigen/Core>

#include "itasc/solver/velocity_solver.hpp"
#include "test_util.hpp"

namespace itasc::test {

// A random prioritised problem: n joints, up to 3 levels of 1..3 rows, unit weights (so
// x = qdot and A^ = A), and a box [lo, hi] that holds 0 (a velocity box: standing still is
// always allowed, as SNS assumes and the Controller's bounds guarantee) or, with off_zero, in
// one problem of ten one joint's box on one side of 0.
struct Problem {
  int n = 0;
  std::vector<int> priority;
  Eigen::MatrixXd A;
  Eigen::VectorXd b, lo, hi;
  std::vector<Eigen::MatrixXd> Ak;
  std::vector<Eigen::VectorXd> bk;
};

inline Problem randomProblem(std::mt19937& rng, int n_min, int n_max, int max_levels, double box_scale,
                      bool off_zero = false) {
  std::uniform_int_distribution<int> nd(n_min, n_max), ld(1, max_levels), md(1, 3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Problem p;
  p.n = nd(rng);
  const int levels = ld(rng);
  std::vector<int> rows;
  int total = 0;
  for (int k = 0; k < levels; ++k) {
    const int m = std::min(md(rng), p.n + 1 - total > 0 ? md(rng) : 1);
    rows.push_back(m);
    total += m;
  }
  p.A = gaussianMatrix(total, p.n, rng);
  p.b = gaussianMatrix(total, 1, rng).col(0);
  for (int k = 0, r = 0; k < levels; ++k) {
    for (int i = 0; i < rows[static_cast<std::size_t>(k)]; ++i) p.priority.push_back(k + 1);
    p.Ak.push_back(p.A.middleRows(r, rows[static_cast<std::size_t>(k)]));
    p.bk.push_back(p.b.segment(r, rows[static_cast<std::size_t>(k)]));
    r += rows[static_cast<std::size_t>(k)];
  }
  p.lo.resize(p.n);
  p.hi.resize(p.n);
  for (int i = 0; i < p.n; ++i) {
    p.lo[i] = -box_scale * (0.1 + u(rng));
    p.hi[i] = box_scale * (0.1 + u(rng));
  }
  if (off_zero && u(rng) < 0.1) {  // a box off zero
    const int i = std::uniform_int_distribution<int>(0, p.n - 1)(rng);
    const double w = p.hi[i] - p.lo[i];
    if (u(rng) < 0.5) p.lo[i] = 0.05 * box_scale, p.hi[i] = p.lo[i] + w;
    else p.hi[i] = -0.05 * box_scale, p.lo[i] = p.hi[i] - w;
  }
  return p;
}

inline SolverOptions undamped() {
  SolverOptions o;
  o.damping_threshold = 1e-12;  // no damping: the exact prioritised pseudoinverse
  return o;
}

inline VelocitySolver makeSolver(const Problem& p, const SolverOptions& o) {
  return VelocitySolver(p.priority, std::vector<double>(p.priority.size(), 1.0), Eigen::VectorXd::Ones(p.n),
                        Eigen::VectorXd::Constant(p.n, 1e300), o);
}

}  // namespace itasc::test
