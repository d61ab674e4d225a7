// The peer stack of the benchmark (bench/peer_stack.hpp: KDL, dynamic-size Eigen SVD, BFL's
// EKF) computes the same cycle as itasc: for seeded states of fig3 (recorded along a run after
// 2 s, and perturbations of them), qdot and the posterior mean and covariance agree to 1e-9.
// itasc runs as a plain EKF (second_order off, one iteration, no fading): its sequential scalar
// updates then equal BFL's batch update in exact arithmetic, as no reading is gated.
#include <gtest/gtest.h>

#include <random>

#include "peer_stack.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

using bench::CycleState;

// P is of order 1e-7 here: besides 1e-9 absolute, compare it relative to the prior's scale.
::testing::AssertionResult covarianceNear(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                          const Eigen::MatrixXd& prior) {
  const double scale = prior.cwiseAbs().maxCoeff();
  ::testing::AssertionResult abs = matrixNear(a, b, 1e-9);
  if (!abs) return abs;
  return matrixNear(a / scale, b / scale, 1e-9);
}

struct Fig3 {
  TaskFile tf;
  Task plain;
  std::vector<CycleState> states;
};

const Fig3& fig3() {
  static const Fig3 f = [] {
    Fig3 d;
    d.tf = loadTaskFile(sourceDir() + "/examples/fig3_plane_barrel_paper_ekf.yaml");
    d.plain = bench::plainEkfTask(d.tf.task);
    // Every 0.25 s from t = 2 s, then seeded perturbations of each: the prior mean moved by
    // half a standard deviation along P's Cholesky factor, and new reading noise.
    const std::vector<CycleState> rec = bench::recordStates(d.tf, 2.0, 12, 250);
    d.states = rec;
    std::mt19937 rng(7);
    std::normal_distribution<double> g(0.0, 1.0);
    for (const CycleState& s : rec) {
      CycleState p = s;
      const Eigen::MatrixXd Lc = s.P.llt().matrixL();
      Eigen::VectorXd w(s.mean.size());
      for (Eigen::Index k = 0; k < w.size(); ++k) w[k] = 0.5 * g(rng);
      p.mean += Lc * w;
      for (Eigen::Index j = 0; j < p.z.size(); ++j) p.z[j] += 0.0005 * g(rng);
      d.states.push_back(p);
    }
    return d;
  }();
  return f;
}

TEST(PeerEquivalence, StatesAreHealthy) {
  const Fig3& f = fig3();
  ASSERT_EQ(f.states.size(), 24u);
  for (const CycleState& s : f.states) {
    ASSERT_EQ(s.chif.size(), 2u);
    EXPECT_TRUE(s.z.allFinite()) << "t = " << s.t << ": both lasers should read";
    EXPECT_TRUE(s.P.allFinite());
  }
}

TEST(PeerEquivalence, OneCycleAgreesWithItasc) {
  const Fig3& f = fig3();
  const int n = f.plain.numJoints();
  bench::PeerStack peer(f.plain);
  for (std::size_t i = 0; i < f.states.size(); ++i) {
    const CycleState& s = f.states[i];
    SCOPED_TRACE("state " + std::to_string(i) + ", t = " + std::to_string(s.t));
    auto c = bench::itascControllerAt(f.plain, s);
    Eigen::VectorXd qdot_itasc(n), qdot_peer(n);
    const CycleStatus st = c->step(s.t, s.q, s.z, qdot_itasc);
    ASSERT_NE(st.health, CycleHealth::Failed);
    ASSERT_EQ(st.estimator.used, 2) << "both readings used";
    ASSERT_EQ(st.estimator.gated, 0) << "no reading gated";
    ASSERT_FALSE(st.estimator.update_rejected);

    peer.reset(s);
    ASSERT_TRUE(peer.cycle(s.t, s.q, s.z, qdot_peer));
    EXPECT_EQ(peer.readingsUsed(), 2);

    EXPECT_TRUE(matrixNear(peer.mean(), c->estimator()->mean(), 1e-9));
    EXPECT_TRUE(covarianceNear(peer.covariance(), c->estimator()->covariance(), s.P));
    EXPECT_TRUE(matrixNear(qdot_peer, qdot_itasc, 1e-9));
    // The intermediate results agree as well (diagnostics for a failure above).
    for (int k = 0; k < f.plain.numFeatures(); ++k) EXPECT_TRUE(matrixNear(peer.chif(k), c->chif(k), 1e-9));
    EXPECT_TRUE(matrixNear(peer.A(), c->A(), 1e-9));
    EXPECT_TRUE(matrixNear(peer.b(), c->b(), 1e-9));
    // The update moved the estimate: the comparison is not between two unchanged priors.
    EXPECT_GT((c->estimator()->mean() - s.mean).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(PeerEquivalence, ComponentsAgreeWithItasc) {
  // The benchmark's component inputs: itasc's linearisation drives both filters' updates.
  const Fig3& f = fig3();
  bench::PeerStack peer(f.plain);
  const auto ne = f.states[0].mean.size();
  ExtendedKalmanFilter ekf(f.states[0].mean, f.states[0].P, Eigen::VectorXd::Ones(ne), Eigen::VectorXd::Zero(ne),
                           static_cast<int>(f.plain.measurements.size()), f.plain.estimator);
  for (const CycleState& s : f.states) {
    const LinearizedMeasurements m = bench::itascLinearization(f.plain, s);
    ekf.reset(s.mean, s.P);
    const EstimatorReport rep = ekf.correct(m);
    ASSERT_EQ(rep.used, 2);
    peer.setEstimate(s.mean, s.P);
    peer.estimatorStep(m);
    EXPECT_TRUE(matrixNear(peer.mean(), ekf.mean(), 1e-9));
    EXPECT_TRUE(covarianceNear(peer.covariance(), ekf.covariance(), s.P));
  }
}

TEST(PeerEquivalence, SolveAgreesWithTheVelocitySolver) {
  // The pseudoinverse alone, on the A and b of itasc's cycles, including damped ones.
  const Fig3& f = fig3();
  const Task& task = f.plain;
  std::vector<int> priority;
  std::vector<double> weight;
  for (const Constraint& c : task.constraints) {
    priority.push_back(c.priority);
    weight.push_back(c.weight);
  }
  Eigen::VectorXd vmax(task.numJoints()), qa(task.numJoints()), qb(task.numJoints());
  for (int j = 0; j < task.numJoints(); ++j) vmax[j] = task.robot.joints()[static_cast<std::size_t>(j)].limits.velocity;
  VelocitySolver solver(priority, weight, task.joint_weights, vmax, task.solver);
  bench::PeerStack peer(task);
  int damped = 0;
  for (const CycleState& s : f.states) {
    auto c = bench::itascControllerAt(task, s);
    (void)c->step(s.t, s.q, s.z, qa);
    for (const double shrink : {1.0, 0.05, 0.01}) {  // shrink A: sigma_min below the damping threshold
      const Eigen::MatrixXd A = shrink * c->A();
      const SolveReport rep = solver.solve(A, c->b(), qa);
      damped += rep.damped;
      ASSERT_TRUE(peer.solve(A, c->b(), qb));
      EXPECT_TRUE(matrixNear(qb, qa, 1e-9)) << "shrink " << shrink << (rep.scaled ? " (scaled)" : "");
    }
  }
  EXPECT_GT(damped, 0);
}

TEST(PeerEquivalence, ConsecutiveCyclesAgree) {
  // 200 consecutive cycles from t = 2 s, each stack with its own warm starts and estimate
  // (the benchmark's replay): they stay together.
  const Fig3& f = fig3();
  const std::vector<CycleState> seq = bench::recordStates(f.tf, 2.0, 200, 1);
  auto c = bench::itascControllerAt(f.plain, seq[0]);
  bench::PeerStack peer(f.plain);
  peer.reset(seq[0]);
  Eigen::VectorXd qa(f.plain.numJoints()), qb(f.plain.numJoints());
  for (std::size_t i = 0; i < seq.size(); ++i) {
    SCOPED_TRACE("cycle " + std::to_string(i));
    const CycleState& s = seq[i];
    const CycleStatus st = c->step(s.t, s.q, s.z, qa);
    ASSERT_EQ(st.estimator.used, 2);
    ASSERT_EQ(st.estimator.gated, 0);
    ASSERT_TRUE(peer.cycle(s.t, s.q, s.z, qb));
    ASSERT_TRUE(matrixNear(peer.mean(), c->estimator()->mean(), 1e-9));
    ASSERT_TRUE(covarianceNear(peer.covariance(), c->estimator()->covariance(), seq[0].P));
    ASSERT_TRUE(matrixNear(qb, qa, 1e-9));
  }
}

}  // namespace
}  // namespace itasc::test
