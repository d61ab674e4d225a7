// BM_itasc_SolveBounded/{0,1}: the bounded velocity solve (SNS, velocity_solver.hpp) on the
// 7-DOF arm: 4 constraints, the flange's linear velocity (3 rows, priority 1) and one angular
// velocity component (priority 2), under 14 joint bounds (lower and upper per joint); /0 the
// bounds are never reached, /1 they are reached in most problems (a +-0.4 rad/s box against
// 0.5 m/s targets). BM_itasc_SolveUnbounded: the same problems by the unbounded solve.
// The _SnsAlone variants: the same problems with SolverOptions::active_set off (SNS alone);
// _General: with SolverOptions::box_path off (the general path, which the box path equals to
// rounding: tests/unit/test_solver_box.cpp). _NoDualBound: with SolverOptions::dual_bound off
// (the active set tried wherever SNS scaled a level, as before the bound; the same qdot bit for
// bit: tests/unit/test_solver_dual_bound.cpp). Counter excluded: the share of problems where
// the bound spared the active set a level.
// BM_floor_BoxFace/{0,1,2}: not a solver, the arithmetic floor of one face of the box path
// (velocity_solver_box.cpp) written with Eigen's fixed-size types, on the same problems with two
// joints fixed at the box: /0 the first level's 3 rows on 5 free joints by LLT<Matrix3d>, /1 the
// same damped (closed-form eigenvalues, then LLT of M + lambda^2 I), /2 all 4 rows stacked by
// LLT<Matrix4d> (a second level's face). BM_itasc_SolveBounded/1 solves about 9 faces a problem:
// the floor tells what a fixed-size rewrite of the faces could save (docs/design.md 11f).
// BM_itasc_SolveBoundedInequalities/{0,1}: the same, plus two output inequalities at priority 1
// (the flange's angular velocity about x and y, rows 4 and 5: |omega_x|, |omega_y| <= 0.1 rad/s
// for /1, 1e3 for /0, never reached), beside the same joint box.
#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "bench_util.hpp"
#include "itasc/kinematics/urdf_loader.hpp"
#include "itasc/solver/velocity_solver.hpp"

namespace itasc::bench {
namespace {

constexpr int kProblems = 256;

struct BoundedProblems {
  std::vector<Eigen::MatrixXd> A, A6;  // A6: A plus the two inequality rows
  std::vector<Eigen::VectorXd> b, b6;
  Eigen::VectorXd tight, wide;
};

const BoundedProblems& problems() {
  static const BoundedProblems p = [] {
    BoundedProblems out;
    const Robot robot = loadUrdf(std::string(ITASC_SOURCE_DIR) + "/models/iiwa7.urdf", "", "");
    RobotData data(robot);
    std::mt19937 rng(7);
    std::normal_distribution<double> g(0.0, 1.0);
    const auto qs = seededConfigurations(robot.numJoints(), kProblems, 7);
    Matrix6X J(6, robot.numJoints());
    for (const Eigen::VectorXd& q : qs) {
      forwardKinematics(robot, q, data);
      frameJacobian(robot, data, robot.tipIndex(), linkPose(data, robot.tipIndex()).p, J);
      Eigen::MatrixXd A(4, robot.numJoints());
      A.topRows(3) = J.topRows(3);
      A.row(3) = J.row(5);
      Eigen::VectorXd b(4);
      for (int i = 0; i < 4; ++i) b[i] = 0.5 * g(rng);
      out.A.push_back(A);
      Eigen::MatrixXd A6(6, robot.numJoints());
      A6.topRows(4) = A;
      A6.row(4) = J.row(3);
      A6.row(5) = J.row(4);
      out.A6.push_back(A6);
      out.b.push_back(b);
      Eigen::VectorXd b6 = Eigen::VectorXd::Zero(6);
      b6.head(4) = b;
      out.b6.push_back(b6);
    }
    out.tight = Eigen::VectorXd::Constant(robot.numJoints(), 0.4);
    out.wide = Eigen::VectorXd::Constant(robot.numJoints(), 1e3);
    return out;
  }();
  return p;
}

VelocitySolver solver(const SolverOptions& o = SolverOptions{}) {
  const int n = static_cast<int>(problems().tight.size());
  return VelocitySolver({1, 1, 1, 2}, {1, 1, 1, 1}, Eigen::VectorXd::Ones(n), Eigen::VectorXd::Constant(n, 1e300), o);
}

SolverOptions snsAlone() {
  SolverOptions o;
  o.active_set = false;
  return o;
}

void solveBounded(benchmark::State& state, const SolverOptions& o, const char* name) {
  const BoundedProblems& p = problems();
  VelocitySolver s = solver(o);
  const Eigen::VectorXd& box = state.range(0) ? p.tight : p.wide;
  const Eigen::VectorXd lower = -box;
  Eigen::VectorXd qdot(box.size());
  std::size_t i = 0;
  double sum = 0;
  long saturating = 0, scaled = 0, solves = 0, active_set = 0, box_path = 0, excluded = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % kProblems;
    const SolveReport r = s.solve(p.A[k], p.b[k], nullptr, lower, box, qdot);
    box_path += r.box_path;
    excluded += r.active_set_excluded > 0;
    saturating += r.saturated > 0;
    active_set += r.active_set_levels > 0;
    scaled += r.scaled;
    ++solves;
    sum += qdot[0];
    benchmark::ClobberMemory();
  }
  state.counters["saturating"] = static_cast<double>(saturating) / static_cast<double>(solves);
  state.counters["scaled"] = static_cast<double>(scaled) / static_cast<double>(solves);
  state.counters["active_set"] = static_cast<double>(active_set) / static_cast<double>(solves);
  state.counters["box_path"] = static_cast<double>(box_path) / static_cast<double>(solves);
  state.counters["excluded"] = static_cast<double>(excluded) / static_cast<double>(solves);
  sink(name, sum);
}
void BM_itasc_SolveBounded(benchmark::State& state) { solveBounded(state, SolverOptions{}, "BM_itasc_SolveBounded"); }
BENCHMARK(BM_itasc_SolveBounded)->Arg(0)->Arg(1);
// The same by the general path (SolverOptions::box_path off: n x n null-space projectors).
void BM_itasc_SolveBounded_General(benchmark::State& state) {
  SolverOptions o;
  o.box_path = false;
  solveBounded(state, o, "BM_itasc_SolveBounded_General");
}
BENCHMARK(BM_itasc_SolveBounded_General)->Arg(0)->Arg(1);
// The same without the dual bound (SolverOptions::dual_bound off).
void BM_itasc_SolveBounded_NoDualBound(benchmark::State& state) {
  SolverOptions o;
  o.dual_bound = false;
  solveBounded(state, o, "BM_itasc_SolveBounded_NoDualBound");
}
BENCHMARK(BM_itasc_SolveBounded_NoDualBound)->Arg(0)->Arg(1);
// The same by SNS alone (SolverOptions::active_set off).
void BM_itasc_SolveBounded_SnsAlone(benchmark::State& state) {
  solveBounded(state, snsAlone(), "BM_itasc_SolveBounded_SnsAlone");
}
BENCHMARK(BM_itasc_SolveBounded_SnsAlone)->Arg(0)->Arg(1);

void solveBoundedInequalities(benchmark::State& state, const SolverOptions& o, const char* name) {
  const BoundedProblems& p = problems();
  const int n = static_cast<int>(p.tight.size());
  VelocitySolver s({1, 1, 1, 2, 1, 1}, {1, 1, 1, 1, 1, 1}, Eigen::VectorXd::Ones(n), Eigen::VectorXd::Constant(n, 1e300),
                   o, {0, 0, 0, 0, 1, 1});
  const Eigen::VectorXd& box = state.range(0) ? p.tight : p.wide;
  const Eigen::VectorXd lower = -box;
  const double w = state.range(0) ? 0.1 : 1e3;
  Eigen::VectorXd rhi = Eigen::VectorXd::Constant(6, w), rlo = -rhi;
  Eigen::VectorXd qdot(box.size());
  std::size_t i = 0;
  double sum = 0;
  long saturating = 0, scaled = 0, active = 0, solves = 0, active_set = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % kProblems;
    const SolveReport r = s.solve(p.A6[k], p.b6[k], nullptr, lower, box, rlo, rhi, qdot);
    saturating += r.saturated > 0;
    active_set += r.active_set_levels > 0;
    scaled += r.scaled;
    active += r.inequalities_active > 0;
    ++solves;
    sum += qdot[0];
    benchmark::ClobberMemory();
  }
  state.counters["saturating"] = static_cast<double>(saturating) / static_cast<double>(solves);
  state.counters["scaled"] = static_cast<double>(scaled) / static_cast<double>(solves);
  state.counters["ineq_active"] = static_cast<double>(active) / static_cast<double>(solves);
  state.counters["active_set"] = static_cast<double>(active_set) / static_cast<double>(solves);
  sink(name, sum);
}
void BM_itasc_SolveBoundedInequalities(benchmark::State& state) {
  solveBoundedInequalities(state, SolverOptions{}, "BM_itasc_SolveBoundedInequalities");
}
BENCHMARK(BM_itasc_SolveBoundedInequalities)->Arg(0)->Arg(1);
void BM_itasc_SolveBoundedInequalities_SnsAlone(benchmark::State& state) {
  solveBoundedInequalities(state, snsAlone(), "BM_itasc_SolveBoundedInequalities_SnsAlone");
}
BENCHMARK(BM_itasc_SolveBoundedInequalities_SnsAlone)->Arg(0)->Arg(1);

void BM_floor_BoxFace(benchmark::State& state) {
  // x = x_F + x_W with x_W at the box (0.4) on the two fixed joints, so that the face solves
  // S_F x_F = b - S_W x_W in the minimum norm: x_F = S_F^T (S_F S_F^T)^-1 (b - S_W x_W).
  const BoundedProblems& p = problems();
  const int n = static_cast<int>(p.tight.size()), kind = static_cast<int>(state.range(0));
  std::vector<Eigen::Matrix<double, 4, 7>> S(kProblems);
  std::vector<std::array<int, 5>> free_joints(kProblems);
  std::vector<Eigen::Vector4d> rhs(kProblems);
  if (n != 7) {
    state.SkipWithError("the floor is written for the 7-joint arm");
    return;
  }
  for (std::size_t k = 0; k < kProblems; ++k) {
    S[k] = p.A[k];
    const int w1 = static_cast<int>(k % 7), w2 = static_cast<int>((k / 7 + 1 + k % 7) % 7);
    const int w2d = w2 == w1 ? (w1 + 1) % 7 : w2;
    rhs[k] = p.b[k] - 0.4 * (S[k].col(w1) + S[k].col(w2d));
    int f = 0;
    for (int j = 0; j < 7; ++j)
      if (j != w1 && j != w2d) free_joints[k][static_cast<std::size_t>(f++)] = j;
  }
  const double eps = SolverOptions{}.damping_threshold, max_damping = SolverOptions{}.max_damping;
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % kProblems;
    const auto& F = free_joints[k];
    double x0 = 0.0;
    if (kind < 2) {
      Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
      for (const int j : F) G.noalias() += S[k].col(j).head<3>() * S[k].col(j).head<3>().transpose();
      if (kind == 1) {
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
        es.computeDirect(G, Eigen::EigenvaluesOnly);
        const double sigma = std::sqrt(std::max(es.eigenvalues()[0], 0.0)), ratio = sigma / eps;
        if (sigma < eps) G.diagonal().array() += max_damping * max_damping * (1.0 - ratio * ratio);
      }
      const Eigen::Vector3d y = Eigen::LLT<Eigen::Matrix3d>(G).solve(rhs[k].head<3>());
      for (const int j : F) x0 += S[k].col(j).head<3>().dot(y);
    } else {
      Eigen::Matrix4d G = Eigen::Matrix4d::Zero();
      for (const int j : F) G.noalias() += S[k].col(j) * S[k].col(j).transpose();
      const Eigen::Vector4d y = Eigen::LLT<Eigen::Matrix4d>(G).solve(rhs[k]);
      for (const int j : F) x0 += S[k].col(j).dot(y);
    }
    sum += x0;
    benchmark::ClobberMemory();
  }
  sink("BM_floor_BoxFace", sum);
}
BENCHMARK(BM_floor_BoxFace)->Arg(0)->Arg(1)->Arg(2);

void BM_itasc_SolveUnbounded(benchmark::State& state) {
  const BoundedProblems& p = problems();
  VelocitySolver s = solver();
  Eigen::VectorXd qdot(p.tight.size());
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % kProblems;
    (void)s.solve(p.A[k], p.b[k], qdot);
    sum += qdot[0];
    benchmark::ClobberMemory();
  }
  sink("BM_itasc_SolveUnbounded", sum);
}
BENCHMARK(BM_itasc_SolveUnbounded);

}  // namespace
}  // namespace itasc::bench
