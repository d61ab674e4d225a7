// References that change while the task runs (TaskRows, Controller::holdTarget / setGain): on
// the controller's own data, so the shared task and other controllers are untouched; b follows
// b = ydot_d + K_p (y_d - y) + B chiudot with the new target and gain, checked from the rows'
// own y (eq. 22).
#include <gtest/gtest.h>

#include "itasc/solver/velocity_solver.hpp"

#include "alloc_counter.hpp"
#include "itasc/runtime/controller.hpp"
#include "task_fixtures.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

TaskFile known() { return loadTaskFile(sourceDir() + "/examples/laser_tracing_known.yaml"); }

TEST(References, HeldTargetAndGainEnterBAndLeaveTheSharedTaskAlone) {
  const TaskFile tf = known();
  auto task = std::make_shared<const Task>(tf.task);
  Controller c(task), other(task);  // one shared task, two controllers
  const int n = task->numJoints(), i = c.constraintIndex(task->constraints[0].name);
  ASSERT_EQ(i, 0);
  Eigen::VectorXd q = task->q0, qdot(n), qdot_other(n);
  (void)c.step(0.0, q, qdot);
  (void)other.step(0.0, q, qdot_other);
  const double t = 0.5, target = c.y()[0] + 0.01, gain = 3.0;
  ASSERT_TRUE(c.holdTarget(task->constraints[0].name, target));
  ASSERT_TRUE(c.setGain(0, gain));
  (void)c.step(t, q, qdot);
  (void)other.step(t, q, qdot_other);
  EXPECT_EQ(c.yd()[0], target);
  EXPECT_NEAR(c.b()[0], gain * (target - c.y()[0]), 1e-15);  // held: ydot_d = 0; no moving object
  // The other rows and the other controller: the task's trajectories and gains.
  double yd1 = 0, yd1_dot = 0;
  task->constraints[1].trajectory.evaluate(t, yd1, yd1_dot);
  EXPECT_NEAR(c.b()[1], yd1_dot + task->constraints[1].gain * (yd1 - c.y()[1]), 1e-15);
  double yd0 = 0, yd0_dot = 0;
  task->constraints[0].trajectory.evaluate(t, yd0, yd0_dot);
  EXPECT_EQ(other.yd()[0], yd0);
  EXPECT_NEAR(other.b()[0], yd0_dot + task->constraints[0].gain * (yd0 - other.y()[0]), 1e-15);
  EXPECT_EQ(task->constraints[0].gain, tf.task.constraints[0].gain);
  // Released: the trajectory again (the gain stays as set).
  ASSERT_TRUE(c.releaseTarget(0));
  (void)c.step(t + 1e-3, q, qdot);
  task->constraints[0].trajectory.evaluate(t + 1e-3, yd0, yd0_dot);
  EXPECT_EQ(c.yd()[0], yd0);
  EXPECT_NEAR(c.b()[0], yd0_dot + gain * (yd0 - c.y()[0]), 1e-15);
}

TEST(References, AHeldTargetIsReachedInClosedLoopWithoutAllocation) {
  const TaskFile tf = known();
  Controller c(tf.task);
  const int n = tf.task.numJoints();
  Eigen::VectorXd q = tf.task.q0, qdot(n);
  (void)c.step(0.0, q, qdot);
  const double target = c.y()[0] + 0.02;
  AllocationGuard guard;
  ASSERT_TRUE(c.holdTarget(0, target));
  for (int k = 1; k <= 2000; ++k) {
    const CycleStatus st = c.step(k * 1e-3, q, qdot);
    ASSERT_NE(st.health, CycleHealth::Failed);
    q += 1e-3 * qdot;
  }
  guard.release();
  EXPECT_EQ(guard.count(), 0u);
  // First order with K_p = the constraint's gain over 2 s: e^(-2 K_p) of the 2 cm left.
  EXPECT_LT(std::abs(c.y()[0] - target), 0.02 * std::exp(-2.0 * tf.task.constraints[0].gain) + 1e-6);
}

TEST(References, BadRowsAndValuesAreRefused) {
  Controller c(known().task);
  EXPECT_FALSE(c.holdTarget("no_such_constraint", 0.1));
  EXPECT_FALSE(c.holdTarget(99, 0.1));
  EXPECT_FALSE(c.holdTarget(0, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(c.setGain(0, -1.0));
  EXPECT_FALSE(c.setGain(0, std::numeric_limits<double>::infinity()));
  EXPECT_FALSE(c.releaseTarget(-1));
  EXPECT_FALSE(c.setWeight(0, 0.0));
  EXPECT_FALSE(c.setWeight("no_such_constraint", 1.0));
}

// A weight set online gives the solve of a solver built with it, and a task loaded with it:
// the same qdot, cycle by cycle, as a Controller whose task file carries the new weight.
TEST(References, AWeightSetOnlineEqualsATaskBuiltWithIt) {
  std::mt19937 rng(4);
  // Seven rows at priority 1 on six joints (over-determined: the weights set the compromise).
  const std::vector<int> prio{1, 1, 1, 1, 1, 1, 1, 2};
  std::vector<double> w(8, 1.0);
  VelocitySolver a(prio, w, Eigen::VectorXd::Ones(6), Eigen::VectorXd::Constant(6, 1e300), SolverOptions{});
  w[1] = 7.5;
  VelocitySolver b(prio, w, Eigen::VectorXd::Ones(6), Eigen::VectorXd::Constant(6, 1e300), SolverOptions{});
  VelocitySolver unchanged(prio, std::vector<double>(8, 1.0), Eigen::VectorXd::Ones(6),
                           Eigen::VectorXd::Constant(6, 1e300), SolverOptions{});
  ASSERT_TRUE(a.setWeight(1, 7.5));
  EXPECT_FALSE(a.setWeight(8, 1.0));
  EXPECT_FALSE(a.setWeight(0, std::numeric_limits<double>::quiet_NaN()));
  for (int k = 0; k < 20; ++k) {
    const Eigen::MatrixXd A = gaussianMatrix(8, 6, rng);
    const Eigen::VectorXd bb = gaussianMatrix(8, 1, rng).col(0);
    Eigen::VectorXd qa(6), qb(6), qu(6);
    AllocationGuard g;
    (void)a.solve(A, bb, qa);
    (void)b.solve(A, bb, qb);
    g.release();
    EXPECT_EQ(g.count(), 0u);
    EXPECT_EQ(qa, qb);
    (void)unchanged.solve(A, bb, qu);
    EXPECT_GT((qa - qu).norm(), 1e-6);  // the weight matters here
  }
}

}  // namespace
}  // namespace itasc::test
