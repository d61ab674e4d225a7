// The control cycle: allocation-free, priorities and weights as the solver promises,
// bounded near singularities, failing safe on bad input.
#include <gtest/gtest.h>

#include <cstdio>

#include "alloc_counter.hpp"
#include "independent_closure.hpp"
#include "itasc/runtime/controller.hpp"
#include "task_fixtures.hpp"

namespace itasc::test {
namespace {

TaskFile example(const std::string& name) { return loadTaskFile(sourceDir() + "/examples/" + name + ".yaml"); }

TEST(Controller, StepAllocatesNothing) {
  for (bool estimated : {false, true}) {
    const TaskFile tf = taskFromYaml(allFeaturesYaml(estimated));
    Controller c(tf.task);
    Eigen::VectorXd q = tf.task.q0, qdot(tf.task.numJoints());
    Eigen::VectorXd z = Eigen::VectorXd::Constant(2, 0.3);
    z[1] = std::numeric_limits<double>::quiet_NaN();  // a missing reading takes the skip path
    (void)c.step(0.0, q, z, qdot);
    AllocationGuard guard;
    for (int k = 1; k <= 200; ++k) {
      (void)c.step(k * 1e-3, q, z, qdot);
      q += 1e-3 * qdot;
    }
    guard.release();
    EXPECT_EQ(guard.count(), 0u) << (estimated ? "with" : "without") << " estimation";
  }
}

TEST(Controller, SecondaryConstraintsDoNotChangeThePrimaryVelocities) {
  // Along the closed-loop run of the prioritised task, a controller with the primary
  // constraints alone, stepped at the same (t, q), asks the same primary velocities A_1 qdot.
  const TaskFile primary = example("laser_tracing_known");
  const TaskFile both = example("laser_tracing_secondary");
  Controller c1(primary.task), c2(both.task);
  const int n = primary.task.numJoints();
  Eigen::VectorXd q = both.task.q0, qd1(n), qd2(n);
  int compared = 0;
  double worst = 0, secondary_effect = 0;
  for (int k = 0; k <= 4000; ++k) {
    const double t = k * 1e-3;
    const CycleStatus s1 = c1.step(t, q, qd1);
    const CycleStatus s2 = c2.step(t, q, qd2);
    ASSERT_NE(s2.health, CycleHealth::Failed);
    if (!s1.solver.scaled && !s2.solver.scaled) {  // one common scale factor would act on both levels
      const Eigen::MatrixXd A1 = c2.A().topRows(4);  // the four primary rows come first
      ASSERT_TRUE(matrixNear(A1, c1.A(), 1e-9));
      worst = std::max(worst, (A1 * qd2 - A1 * qd1).cwiseAbs().maxCoeff());
      secondary_effect = std::max(secondary_effect, (qd2 - qd1).norm());
      ++compared;
    }
    q += 1e-3 * qd2;
  }
  EXPECT_EQ(compared, 4001);
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(secondary_effect, 1e-3);  // the secondary levels do act
}

// Seven constraints at one priority for six joints: qdot is the weighted least-squares
// solution (A^T W A)^-1 A^T W b, with A and b built here independently of the Controller:
//  * A = d y / d q by central differences (h = 3e-6 rad) of the constrained outputs y(q), each
//    loop closed by Gauss-Newton on the test's own LoopData (tolerance 1e-14) at q +- h e_j.
//    Truncation h^2/6 |d3 y / dq3|, with |d3 y / dq3| up to ~1.5e3 here (the error scales as h^2:
//    2.5e-6 at h = 1e-4), ~2.3e-9; closure error 1e-14 / h ~ 3e-9. Tolerance 2e-8 on A and qdot;
//  * b = y_d-dot + K_p (y_d - y) from the constraints' trajectories (Trajectory::evaluate),
//    gains and the y closed here (no moving object: B chi_u-dot = 0).
// 100 random configurations within 0.05 rad per joint of the task's closed-loop path (seed 2);
// those where the joint-velocity limits scaled qdot (no longer the least-squares solution) are
// skipped, but counted: at least 90 must be compared (95 are), so that a skip of every trial
// fails. (Around q0 at t up to 3 s, as this test drew them before, 92 of 100 were scaled: the
// target runs away from a robot kept at q0.)
TEST(Controller, OverConstrainedTaskGivesTheWeightedLeastSquaresSolution) {
  TaskFile tf = example("laser_tracing_weighted");
  tf.task.solver.damping_threshold = 0;  // compare with the undamped closed form
  Controller c(tf.task);
  const int n = tf.task.numJoints(), m = tf.task.numConstraints();
  ASSERT_GT(m, n) << "over-constrained";
  Eigen::VectorXd qdot(n);
  Eigen::VectorXd w(m);
  for (int i = 0; i < m; ++i) w[i] = tf.task.constraints[static_cast<std::size_t>(i)].weight;
  IndependentClosure closure(tf.task);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  const double h = 3e-6;
  int compared = 0;
  double worst_qdot = 0, worst_A = 0, worst_b = 0;
  // The trials are taken along the closed-loop run of the task (a second Controller, 1 ms
  // cycles): at the q of the path at t = 0.03 trial, perturbed. Far from the path the feedback
  // K_p (y_d - y) asks for more than the joints' velocity limits, and qdot is scaled.
  Controller path(tf.task);
  Eigen::VectorXd q_path = tf.task.q0, qdot_path(n), q_at_t = q_path;
  int cycle = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const double t = trial * 0.03;
    for (; cycle <= 30 * trial; ++cycle) {  // the path up to and including the cycle at t
      q_at_t = q_path;
      ASSERT_NE(path.step(cycle * 1e-3, q_path, qdot_path).health, CycleHealth::Failed);
      q_path += 1e-3 * qdot_path;
    }
    Eigen::VectorXd q = q_at_t;
    for (int i = 0; i < n; ++i) q[i] += u(rng);
    const CycleStatus st = c.step(t, q, qdot);
    ASSERT_NE(st.health, CycleHealth::Failed) << "trial " << trial;
    if (st.solver.scaled) continue;
    // A by central differences of y(q), b from the trajectories and y.
    closure.restartFromInitialGuesses();
    ASSERT_TRUE(closure.close(q, tf.task.uncertaintyValues())) << "trial " << trial;
    const Eigen::VectorXd y = closure.outputs(q);
    Eigen::MatrixXd A(m, n);
    for (int j = 0; j < n; ++j) {
      IndependentClosure plus = closure, minus = closure;  // warm-started at q
      Eigen::VectorXd qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      ASSERT_TRUE(plus.close(qp, tf.task.uncertaintyValues()));
      ASSERT_TRUE(minus.close(qm, tf.task.uncertaintyValues()));
      A.col(j) = (plus.outputs(qp) - minus.outputs(qm)) / (2 * h);
    }
    Eigen::VectorXd b(m);
    for (int i = 0; i < m; ++i) {
      const Constraint& ci = tf.task.constraints[static_cast<std::size_t>(i)];
      double yd = 0, yd_dot = 0;
      ci.trajectory.evaluate(t, yd, yd_dot);
      b[i] = yd_dot + ci.gain * (yd - y[i]);
    }
    const Eigen::VectorXd ref = (A.transpose() * w.asDiagonal() * A).ldlt().solve(A.transpose() * w.asDiagonal() * b);
    worst_qdot = std::max(worst_qdot, (qdot - ref).cwiseAbs().maxCoeff());
    worst_A = std::max(worst_A, (c.A() - A).cwiseAbs().maxCoeff());
    worst_b = std::max(worst_b, (c.b() - b).cwiseAbs().maxCoeff());
    EXPECT_TRUE(matrixNear(c.A(), A, 2e-8)) << "A against finite differences of y(q), trial " << trial;
    EXPECT_TRUE(matrixNear(c.b(), b, 1e-9)) << "b, trial " << trial;
    EXPECT_TRUE(matrixNear(qdot, ref, 2e-8)) << "qdot against the weighted least squares, trial " << trial;
    // The residual is not zero: the compromise is a real one (seven rows, six joints).
    EXPECT_GT((A * ref - b).norm(), 1e-6) << "trial " << trial;
    ++compared;
  }
  std::printf("weighted least squares: %d of 100 trials compared; max |qdot - ref| %.2g, |A - A_fd| %.2g, |b - b_ref| %.2g\n",
              compared, worst_qdot, worst_A, worst_b);
  EXPECT_GE(compared, 90) << "trials with scaled qdot are skipped; at most 10 of 100 may be";
}

TEST(Controller, NearAWristSingularityQdotStaysBoundedAndTheStatusSaysDegraded) {
  // A 6-DOF pose task on the PUMA's flange while the wrist (q5) passes through 0, where
  // joints 4 and 6 align. The target asks for a rotation about the lost direction.
  const std::string yaml = R"(
robot:
  urdf: ../models/puma560.urdf
  q0: [0.25, 0.88, -3.19, 0.0, 0.0, 3.39]
objects:
  target: {frame: [{xyz: [0.6, 0.0, 0.7]}]}
  tool: {parent: flange}
features:
  p: {type: frame_to_frame, o1: target, o2: tool}
constraints:
  - {output: p.x, trajectory: {type: ramp, from: 0.0, to: 0.01, t_start: 0, t_end: 1}}
  - {output: p.y, trajectory: 0.0}
  - {output: p.z, trajectory: 0.0}
  - {output: p.yaw, trajectory: 0.0}
  - {output: p.pitch, trajectory: {type: sine, amplitude: 0.3, period: 2}}
  - {output: p.roll, trajectory: 0.0}
)";
  TaskFile tf = taskFromYaml(yaml);
  Controller c(tf.task);
  const int n = tf.task.numJoints();
  Eigen::VectorXd q = tf.task.q0, qdot(n);
  bool damped = false;
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    const CycleStatus st = c.step(k * 1e-3, q, qdot);
    ASSERT_NE(st.health, CycleHealth::Failed) << "k " << k;
    ASSERT_TRUE(qdot.allFinite());
    damped |= st.solver.damped;
    if (st.solver.damped) {
      EXPECT_EQ(st.health, CycleHealth::Degraded);
    }
    worst = std::max(worst, qdot.cwiseAbs().maxCoeff());
    q += 1e-3 * qdot;
  }
  EXPECT_TRUE(damped);
  EXPECT_LE(worst, 4.0 + 1e-9);  // within the joint velocity limits of the model
}

TEST(Controller, NonFiniteOrMissizedJointPositionsFailSafeWithZeroVelocity) {
  const TaskFile tf = example("laser_tracing_known");
  Controller c(tf.task);
  Eigen::VectorXd q = tf.task.q0, qdot = Eigen::VectorXd::Ones(tf.task.numJoints());
  q[2] = std::numeric_limits<double>::infinity();
  CycleStatus st = c.step(0.0, q, qdot);
  EXPECT_EQ(st.health, CycleHealth::Failed);
  EXPECT_TRUE(st.invalid_input);
  EXPECT_TRUE(matrixNear(qdot, Eigen::VectorXd::Zero(tf.task.numJoints()), 0.0));
  Eigen::VectorXd short_q(3);
  short_q.setZero();
  st = c.step(0.0, short_q, qdot);
  EXPECT_EQ(st.health, CycleHealth::Failed);
  // And it recovers with a good input.
  st = c.step(0.001, tf.task.q0, qdot);
  EXPECT_EQ(st.health, CycleHealth::Ok);
}

}  // namespace
}  // namespace itasc::test
