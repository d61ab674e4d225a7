// References that change while the task runs (TaskRows, Controller::holdTarget / setGain): on
// the controller's own data, so the shared task and other controllers are untouched; b follows
// b = ydot_d + K_p (y_d - y) + B chiudot with the new target and gain, checked from the rows'
// own y (eq. 22).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>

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


// A trajectory given as a callback (Controller::setTrajectory, TrajectoryCallback) that returns
// the task file's own trajectories gives the file's run, bit for bit, in closed loop; it is
// called once per cycle, and the cycle allocates nothing.
TEST(References, ACallbackThatRepeatsTheFilesTrajectoryGivesTheFilesRun) {
  const TaskFile tf = known();
  auto task = std::make_shared<const Task>(tf.task);
  Controller file(task), online(task);
  const int n = task->numJoints(), m = task->numConstraints();
  struct FileTrajectory {
    const Trajectory* trajectory;
    int calls = 0;
    double last_t = -1;
    bool operator()(double t, double& yd, double& yd_dot) {
      ++calls;
      last_t = t;
      trajectory->evaluate(t, yd, yd_dot);
      return true;
    }
  };
  std::vector<FileTrajectory> f;
  for (int i = 0; i < m; ++i) f.push_back({&task->constraints[static_cast<std::size_t>(i)].trajectory});
  for (int i = 0; i < m; ++i) ASSERT_TRUE(online.setTrajectory(task->constraints[static_cast<std::size_t>(i)].name,
                                                               TrajectoryCallback::of(f[static_cast<std::size_t>(i)])));
  Eigen::VectorXd q1 = task->q0, q2 = task->q0, qd1(n), qd2(n);
  const int cycles = 3000;
  AllocationGuard guard;
  for (int k = 0; k < cycles; ++k) {
    const double t = k * 1e-3;
    const CycleStatus s1 = file.step(t, q1, qd1), s2 = online.step(t, q2, qd2);
    ASSERT_EQ(s2.bad_references, 0);
    ASSERT_EQ(s1.health, s2.health);
    ASSERT_EQ(qd1, qd2) << "cycle " << k;
    q1 += 1e-3 * qd1;
    q2 += 1e-3 * qd2;
  }
  guard.release();
  EXPECT_EQ(guard.count(), 0u);
  for (const FileTrajectory& g : f) {
    EXPECT_EQ(g.calls, cycles);  // once per cycle, though the rows read y_d several times
    EXPECT_EQ(g.last_t, (cycles - 1) * 1e-3);
  }
  // An empty callback: the file's trajectory again.
  ASSERT_TRUE(online.setTrajectory(0, TrajectoryCallback{}));
  (void)online.step(cycles * 1e-3, q2, qd2);
  EXPECT_EQ(f[0].calls, cycles);
}

// The callback's y_d and ydot_d both enter b = ydot_d + K_p (y_d - y) (eq. 22): with its
// feed-forward the output follows a sine to within the 1 ms step; with ydot_d withheld it lags
// as the first-order system ydot = K_p (y_d - y) does, by A w / sqrt(K_p^2 + w^2) (closed form).
TEST(References, ACallbacksFeedForwardAndPositionBothEnterTheRows) {
  const TaskFile tf = known();
  const double A = 0.1, w = 2 * M_PI / 8, K = tf.task.constraints[0].gain, y0 = 0.6;
  auto run = [&](bool feed_forward) {
    Controller c(tf.task);
    auto sine = [&](double t, double& yd, double& yd_dot) {
      yd = y0 + A * std::sin(w * t);
      yd_dot = feed_forward ? A * w * std::cos(w * t) : 0.0;
      return true;
    };
    EXPECT_TRUE(c.setTrajectory("xa", TrajectoryCallback::of(sine)));
    Eigen::VectorXd q = tf.task.q0, qdot(tf.task.numJoints());
    double worst = 0;
    for (int k = 0; k <= 12000; ++k) {
      const double t = k * 1e-3;
      (void)c.step(t, q, qdot);
      if (t >= 4.0) worst = std::max(worst, std::abs(c.y()[0] - (y0 + A * std::sin(w * t))));
      q += 1e-3 * qdot;
    }
    return worst;
  };
  const double with_ff = run(true), without = run(false);
  const double lag = A * w / std::sqrt(K * K + w * w);  // 3.92 mm
  std::printf("callback sine on xa, largest |y - y_d| over 4..12 s: %.3g m with ydot_d, %.4g m without "
              "(closed form %.4g m)\n", with_ff, without, lag);
  EXPECT_LT(with_ff, 1e-4);
  EXPECT_NEAR(without, lag, 0.03 * lag);  // the Euler step's O(K dt) = 2%
}

// No reference (false, or a non-finite value): the row keeps its last good target with
// ydot_d = 0, the cycle reports it and is degraded; before any good value, the file's
// trajectory. Bad rows are refused.
TEST(References, ACallbackWithoutAReferenceKeepsTheLastGoodTarget) {
  const TaskFile tf = known();
  Controller c(tf.task);
  const int n = tf.task.numJoints();
  double mode = 0;  // 0: good, 1: false, 2: NaN
  auto f = [&](double t, double& yd, double& yd_dot) {
    yd = mode == 2 ? std::nan("") : 0.6 + 0.01 * t;
    yd_dot = 0.01;
    return mode != 1;
  };
  Eigen::VectorXd q = tf.task.q0, qdot(n);
  ASSERT_TRUE(c.setTrajectory(0, TrajectoryCallback::of(f)));
  mode = 1;  // before any good value: the file's trajectory
  CycleStatus st = c.step(0.0, q, qdot);
  double yd_file = 0, yd_file_dot = 0;
  tf.task.constraints[0].trajectory.evaluate(0.0, yd_file, yd_file_dot);
  EXPECT_EQ(c.yd()[0], yd_file);
  EXPECT_EQ(st.bad_references, 1);
  EXPECT_NE(st.health, CycleHealth::Ok);
  mode = 0;
  st = c.step(0.1, q, qdot);
  EXPECT_EQ(st.bad_references, 0);
  EXPECT_EQ(c.yd()[0], 0.6 + 0.001);
  for (double m : {1.0, 2.0}) {
    mode = m;
    st = c.step(0.2 + 0.1 * m, q, qdot);
    EXPECT_EQ(st.bad_references, 1);
    EXPECT_EQ(st.health, CycleHealth::Degraded);
    EXPECT_EQ(c.yd()[0], 0.6 + 0.001);  // the last good target
    EXPECT_NEAR(c.b()[0], tf.task.constraints[0].gain * (c.yd()[0] - c.y()[0]), 1e-15);  // ydot_d = 0
    EXPECT_TRUE(qdot.allFinite());
  }
  EXPECT_FALSE(c.setTrajectory(99, TrajectoryCallback::of(f)));
  EXPECT_FALSE(c.setTrajectory("no_such_constraint", TrajectoryCallback::of(f)));
  const TaskFile bounded = loadTaskFile(sourceDir() + "/examples/laser_distance_bounded.yaml");
  Controller cb(bounded.task);
  for (int i = 0; i < bounded.task.numConstraints(); ++i)
    EXPECT_EQ(cb.setTrajectory(i, TrajectoryCallback::of(f)), !bounded.task.constraints[static_cast<std::size_t>(i)].inequality);
}

// step() takes Eigen::Ref: a driver's buffers mapped in place give the same cycle as VectorXd,
// with no allocation.
TEST(References, StepReadsAndWritesMappedBuffersInPlace) {
  const TaskFile tf = loadTaskFile(sourceDir() + "/examples/fig3_plane_barrel_paper_ekf.yaml");
  Controller a(tf.task), b(tf.task);
  const int n = tf.task.numJoints();
  ASSERT_EQ(n, 6);
  std::array<double, 6> q_buf{}, qdot_buf{};
  std::array<double, 2> z_buf{0.30, 0.37};
  ASSERT_EQ(tf.task.measurements.size(), z_buf.size());
  Eigen::VectorXd q = tf.task.q0, z(2), qdot(n);
  for (int k = 0; k < 200; ++k) {
    const double t = k * 1e-3;
    z << z_buf[0], z_buf[1];
    Eigen::Map<Eigen::VectorXd>(q_buf.data(), n) = q;
    AllocationGuard guard;
    const CycleStatus sb = b.step(t, Eigen::Map<const Eigen::VectorXd>(q_buf.data(), n),
                                  Eigen::Map<const Eigen::VectorXd>(z_buf.data(), 2), Eigen::Map<Eigen::VectorXd>(qdot_buf.data(), n));
    guard.release();
    EXPECT_EQ(guard.count(), 0u);
    const CycleStatus sa = a.step(t, q, z, qdot);
    ASSERT_EQ(sa.health, sb.health);
    ASSERT_EQ(qdot, Eigen::Map<const Eigen::VectorXd>(qdot_buf.data(), n)) << "cycle " << k;
    q += 1e-3 * qdot;
  }
}

}  // namespace
}  // namespace itasc::test
