// The bounded, prioritised solve against an off-line QP solver from Debian: ALGLIB's minqp
// (libalglib-dev, dense interior point; in the tests only). The strictly prioritised optimum
// under the box is a chain of convex QPs (lexicographic_reference.hpp derives why the images
// are unique):
//
//   level k:  min ||A_k x - b_k||^2  s.t.  lo <= x <= hi,  |A_j x - y_j| <= tol_j  (j < k),
//   last:     min ||x||^2            s.t.  the same for every level,
//
// with y_j = A_j x_j the chain's own images (a range of width tol_j instead of an equality, so
// that the solver's own rounding at level j cannot make level j + 1 infeasible). In ALGLIB's
// form 0.5 x'Qx + c'x: Q = 2 A'A, c = -2 A'b. This checks the enumeration reference (images
// per level), and SNS as the enumeration test does: no level served better than the optimum.
#include <gtest/gtest.h>

#include <cstdio>

#include "bounded_problems.hpp"
#include "itasc/solver/velocity_solver.hpp"
#include "lexicographic_reference.hpp"

#if ITASC_HAVE_ALGLIB
#include <libalglib/optimization.h>
#endif

namespace itasc::test {
namespace {

#if ITASC_HAVE_ALGLIB
struct QpChain {
  std::vector<Eigen::VectorXd> images;
  std::vector<double> residual;
  Eigen::VectorXd x;
  bool ok = false;
};

// min ||A x - b||^2 over the box and the carried ranges l <= E x <= u; false unless ALGLIB
// reports convergence (termination type > 0).
bool boxQp(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
           const Eigen::MatrixXd& E, const Eigen::VectorXd& l, const Eigen::VectorXd& u, Eigen::VectorXd& x) {
  const Eigen::Index n = A.cols();
  const Eigen::MatrixXd Q = 2.0 * A.transpose() * A;
  const Eigen::VectorXd c = -2.0 * A.transpose() * b;
  alglib::real_2d_array aq, ac;
  alglib::real_1d_array ab, al, au, bl, bu, s, xs;
  aq.setlength(n, n);
  ab.setlength(n);
  bl.setlength(n);
  bu.setlength(n);
  s.setlength(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) aq(i, j) = Q(i, j);
    ab[i] = c[i];
    bl[i] = lo[i];
    bu[i] = hi[i];
    s[i] = 1.0;
  }
  alglib::minqpstate state;
  alglib::minqpreport rep;
  alglib::minqpcreate(n, state);
  alglib::minqpsetquadraticterm(state, aq);
  alglib::minqpsetlinearterm(state, ab);
  alglib::minqpsetbc(state, bl, bu);
  if (E.rows() > 0) {
    ac.setlength(E.rows(), n);
    al.setlength(E.rows());
    au.setlength(E.rows());
    for (Eigen::Index i = 0; i < E.rows(); ++i) {
      for (Eigen::Index j = 0; j < n; ++j) ac(i, j) = E(i, j);
      al[i] = l[i];
      au[i] = u[i];
    }
    alglib::minqpsetlc2dense(state, ac, al, au, E.rows());
  }
  alglib::minqpsetscale(state, s);
  alglib::minqpsetalgodenseipm(state, 1e-12);
  alglib::minqpoptimize(state);
  alglib::minqpresults(state, xs, rep);
  if (rep.terminationtype <= 0) return false;
  x.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) x[i] = xs[i];
  return true;
}

QpChain lexicographicByQp(const std::vector<Eigen::MatrixXd>& A, const std::vector<Eigen::VectorXd>& b,
                          const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  const Eigen::Index n = lo.size();
  QpChain out;
  Eigen::MatrixXd E(0, n);
  Eigen::VectorXd l(0), u(0), x;
  for (std::size_t k = 0; k <= A.size(); ++k) {
    const bool last = k == A.size();  // min ||x||^2
    const Eigen::MatrixXd Ak = last ? Eigen::MatrixXd::Identity(n, n) : A[k];
    const Eigen::VectorXd bk = last ? Eigen::VectorXd::Zero(n) : b[k];
    if (!boxQp(Ak, bk, lo, hi, E, l, u, x)) return out;
    if (last) break;
    const Eigen::VectorXd y = Ak * x;
    out.images.push_back(y);
    out.residual.push_back((y - bk).norm());
    const Eigen::Index r = E.rows(), m = Ak.rows();
    E.conservativeResize(r + m, n);
    E.bottomRows(m) = Ak;
    l.conservativeResize(r + m);
    u.conservativeResize(r + m);
    for (Eigen::Index i = 0; i < m; ++i) {
      const double tol = 1e-8 * (1.0 + std::abs(y[i]));
      l[r + i] = y[i] - tol;
      u[r + i] = y[i] + tol;
    }
  }
  out.x = x;
  out.ok = true;
  return out;
}
#endif

TEST(SolverAlglib, LexicographicOptimumByQpChainAgreesWithTheEnumerationAndBoundsSns) {
#if !ITASC_HAVE_ALGLIB
  GTEST_SKIP() << "libalglib-dev not found at configure time (scripts/install-deps.sh installs it)";
#else
  std::mt19937 rng(5);  // the enumeration test's problems (test_solver_bounds.cpp)
  const int trials = exhaustiveTrials(400);
  int compared = 0, qp_failed = 0, images_agree = 0, sns_equal = 0;
  double worst_image = 0.0, worst_x = 0.0;
  for (int trial = 0; trial < trials; ++trial) {
    Problem p = randomProblem(rng, 2, 7, 3, 1.0);
    const LexicographicResult opt = lexicographicOptimum(p.Ak, p.bk, p.lo, p.hi);
    ASSERT_TRUE(opt.ok);
    const QpChain qp = lexicographicByQp(p.Ak, p.bk, p.lo, p.hi);
    if (!qp.ok) {
      ++qp_failed;
      continue;
    }
    ++compared;
    double image_gap = 0.0;
    for (std::size_t k = 0; k < p.Ak.size(); ++k)
      image_gap = std::max(image_gap, (qp.images[k] - opt.images[k]).norm() / (1.0 + p.bk[k].norm()));
    worst_image = std::max(worst_image, image_gap);
    worst_x = std::max(worst_x, (qp.x - opt.x).norm() / (1.0 + opt.x.norm()));
    images_agree += image_gap < 1e-5;
    EXPECT_LT(image_gap, 1e-5) << "trial " << trial << ": the QP chain and the enumeration disagree";

    VelocitySolver s = makeSolver(p, undamped());
    Eigen::VectorXd qdot(p.n);
    (void)s.solve(p.A, p.b, nullptr, p.lo, p.hi, qdot);
    bool equal = true;
    for (std::size_t k = 0; k < p.Ak.size(); ++k) {
      const double scale = 1.0 + p.bk[k].norm();
      if ((p.Ak[k] * qdot - qp.images[k]).norm() <= 1e-5 * scale) continue;
      equal = false;
      EXPECT_GE((p.Ak[k] * qdot - p.bk[k]).norm(), qp.residual[k] - 1e-5 * scale)
          << "trial " << trial << " level " << k + 1 << ": SNS serves a level better than the QP chain's optimum";
      break;
    }
    sns_equal += equal;
  }
  std::printf("QP chain (ALGLIB minqp, dense IPM) vs enumeration, %d problems: %d compared (%d QP failures);\n"
              "  images agree to 1e-5 in %d, worst image gap %.2g, worst x gap %.2g (relative);\n"
              "  SNS equal to the QP chain's optimum at every level in %d of %d\n",
              trials, compared, qp_failed, images_agree, worst_image, worst_x, sns_equal, compared);
  EXPECT_GE(compared, trials * 98 / 100);
#endif
}

}  // namespace
}  // namespace itasc::test
