// Per-feature health (docs/design.md "When a loop breaks"): the laser kinds' recovery outputs
// and their gradients against finite differences, the assembled recovery row against finite
// differences through the robot's kinematics, and the cycle with a lost feature: the other
// features served, the lost one steered back and re-entering, no step in qdot, no allocation.
#include <gtest/gtest.h>

#include <random>

#include "alloc_counter.hpp"
#include "itasc/io/task_file.hpp"
#include "itasc/runtime/controller.hpp"
#include "itasc/task/loop_closure.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

TaskFile example(const std::string& name) { return loadTaskFile(sourceDir() + "/examples/" + name + ".yaml"); }

// X moved by the twist [v; w] (in w, about X's origin) for time h: p + v h, exp(w h) R.
Pose moved(const Pose& X, const Vector6& twist, double h) {
  Pose Y = X;
  Y.p = X.p + h * twist.head<3>();
  const Eigen::Vector3d w = h * twist.tail<3>();
  if (w.norm() > 0) Y.R = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() * X.R;
  return Y;
}

Pose randomPose(std::mt19937& g, double reach) {
  std::uniform_real_distribution<double> u(-1, 1);
  Pose X = Pose::Identity();
  X.p = reach * Eigen::Vector3d(u(g), u(g), u(g));
  X.R = Eigen::Quaterniond(u(g), u(g), u(g), u(g)).normalized().toRotationMatrix();
  return X;
}

// The gradient g of each kind's recovery output against central differences of y_r along
// random relative twists, moving o2 (the laser) and o1 (the surface) in turn: ydot_r = g.[v; w]
// with [v; w] the twist of o2 relative to o1, about o2's origin.
int checkGradient(const VirtualKinematicChain& f, bool move_o1) {
  std::mt19937 g(move_o1 ? 8 : 7);
  std::normal_distribution<double> n(0, 1);
  int checked = 0;
  for (int trial = 0; trial < 4000 && checked < 200; ++trial) {
    const Pose X1 = randomPose(g, 0.3), X2 = randomPose(g, 1.0);
    RecoveryOutput r;
    if (!f.kind->recovery(f, X1, X2, r)) continue;
    Vector6 twist;
    for (int i = 0; i < 6; ++i) twist[i] = n(g);
    const double h = 1e-6;
    RecoveryOutput rp, rm;
    bool ok;
    if (!move_o1) {
      ok = f.kind->recovery(f, X1, moved(X2, twist, h), rp) && f.kind->recovery(f, X1, moved(X2, twist, -h), rm);
    } else {
      // o1 moved by -t about o2's origin (o2 then moves by t relative to o1): about o1's own
      // origin that twist is [-v + (-w) x (p1 - p2); -w].
      Vector6 t1;
      t1.tail<3>() = -twist.tail<3>();
      t1.head<3>() = -twist.head<3>() + (-twist.tail<3>()).cross(X1.p - X2.p);
      ok = f.kind->recovery(f, moved(X1, t1, h), X2, rp) && f.kind->recovery(f, moved(X1, t1, -h), X2, rm);
    }
    if (!ok) continue;
    const double fd = (rp.value - rm.value) / (2 * h);
    const double an = r.gradient.dot(twist);
    EXPECT_NEAR(an, fd, 1e-6 * (1 + std::abs(fd))) << f.typeName() << " trial " << trial;
    ++checked;
  }
  return checked;
}

TEST(FeatureRecovery, LaserOnCylinderGradientAgainstFiniteDifferences) {
  const VirtualKinematicChain f = makeLaserOnCylinder("b", 0, 1, 0.285);
  EXPECT_EQ(checkGradient(f, false), 200);  // the laser moved
  EXPECT_EQ(checkGradient(f, true), 200);   // the barrel moved
}

TEST(FeatureRecovery, LaserOnPlaneGradientAgainstFiniteDifferences) {
  const VirtualKinematicChain f = makeLaserOnPlane("a", 0, 1);
  EXPECT_EQ(checkGradient(f, false), 200);  // the laser moved
  EXPECT_EQ(checkGradient(f, true), 200);   // the plane moved
}

TEST(FeatureRecovery, CylinderOutputContinuesTheClosureAtTheSilhouette) {
  // A beam that grazes the barrel: its line lies exactly R from the axis, and the closed form's
  // entering root is the closest approach. Just outside, the output is R + epsilon; a beam that
  // meets the barrel at 60 degrees from the normal lies at R sin 60 from the axis (the target).
  const double R = 0.285;
  const VirtualKinematicChain f = makeLaserOnCylinder("b", 0, 1, R);
  const Pose X1 = Pose::Identity();  // the axis along x of w
  for (double rho : {R + 1e-9, R + 0.05, 2.0 * R}) {
    Pose X2 = Pose::Identity();
    X2.p = Eigen::Vector3d(0.1, rho, 1.0);                           // the laser above the barrel
    X2.R = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();  // beam along -z
    RecoveryOutput r;
    ASSERT_TRUE(f.kind->recovery(f, X1, X2, r));
    EXPECT_NEAR(r.value, rho, 1e-12);
    EXPECT_NEAR(r.target, R * std::sin(M_PI / 3), 1e-12);
  }
  // Pointing away from the axis (closest approach behind the laser): no recovery.
  Pose X2 = Pose::Identity();
  X2.p = Eigen::Vector3d(0.1, 0.5, 1.0);
  RecoveryOutput r;
  EXPECT_FALSE(f.kind->recovery(f, X1, X2, r));
}

TEST(FeatureRecovery, TheRecoveryRowAgainstFiniteDifferencesThroughTheRobot) {
  // aq = g^T J_q about the robot-side origin of o2: the change of y_r for a joint step, through
  // the robot's forward kinematics, at configurations where the barrel's beam misses.
  const TaskFile tf = example("laser_leaves_barrel");
  const Task& task = tf.task;
  const int n = task.numJoints(), fb = task.featureIndex("b"), fa = task.featureIndex("a");
  RobotData rd(task.robot);
  const Eigen::VectorXd chiu = task.uncertaintyValues();
  std::mt19937 g(3);
  std::normal_distribution<double> u(0, 0.6);
  Matrix6X jq(6, n), ju(6, task.numUncertain());
  Eigen::VectorXd aq(n), au(task.numUncertain());
  int checked = 0;
  for (int trial = 0; trial < 2000 && checked < 60; ++trial) {
    Eigen::VectorXd q = task.q0;
    for (int i = 0; i < n; ++i) q[i] += u(g);
    for (int f : {fa, fb}) {
      LoopData d(task, f);
      forwardKinematics(task.robot, q, rd);
      loopPoses(task, f, rd, chiu, d);
      RecoveryOutput r;
      if (!recoveryRows(task, f, rd, d, r, jq, ju, aq, au)) continue;
      for (int i = 0; i < n; ++i) {
        const double h = 1e-6;
        double v[2];
        for (int s = 0; s < 2; ++s) {
          Eigen::VectorXd qs = q;
          qs[i] += s ? -h : h;
          forwardKinematics(task.robot, qs, rd);
          LoopData ds(task, f);
          loopPoses(task, f, rd, chiu, ds);
          RecoveryOutput rs;
          ASSERT_TRUE(task.features[static_cast<std::size_t>(f)].kind->recovery(task.features[static_cast<std::size_t>(f)],
                                                                                 ds.X_W_O1, ds.X_W_O2, rs));
          v[s] = rs.value;
        }
        EXPECT_NEAR(aq[i], (v[0] - v[1]) / (2 * h), 1e-6) << "feature " << f << " joint " << i;
      }
      ++checked;
    }
  }
  EXPECT_GE(checked, 60);
}

// The path that leaves the barrel, stepped in closed loop: the plane is served throughout, the
// barrel's feature is lost and re-acquired, the robot never holds, and the command never steps
// by more than the ramp and the solver's own tracking allow.
TEST(FeatureHealth, APathThatLeavesTheBarrelDropsOnlyItsFeatureAndReacquiresIt) {
  const TaskFile tf = example("laser_leaves_barrel");
  Controller c(tf.task);
  const int n = tf.task.numJoints(), fa = tf.task.featureIndex("a"), fb = tf.task.featureIndex("b");
  Eigen::VectorXd q = tf.task.q0, qdot(n), last = Eigen::VectorXd::Zero(n);
  int lost = 0, reacquired = 0, recovering = 0;
  bool was_lost = false;
  double worst_step = 0;
  (void)c.step(0.0, q, qdot);
  q += 1e-3 * qdot;
  last = qdot;
  // The plane's rows (feature a's), which its level meets exactly: the ramp of b's transitions
  // leaves them to their own solve but for their mismatch at the switch, which decays with its
  // own weight (SafetyFilter): A_a qdot = b_a + w_c c0_a.
  std::vector<int> rows_a;
  for (int i = 0; i < tf.task.numConstraints(); ++i)
    if (const Output& o = tf.task.constraints[static_cast<std::size_t>(i)].output; o.kind == Output::Kind::Feature && o.feature == fa)
      rows_a.push_back(i);
  ASSERT_EQ(rows_a.size(), 2u);
  int ramping = 0;
  double worst_a = 0, worst_c0 = 0;
  AllocationGuard guard;
  for (int k = 1; k <= 16000; ++k) {
    const CycleStatus st = c.step(k * 1e-3, q, qdot);
    if (st.ramping) {
      ++ramping;
      const double w = c.safety().mismatchWeight();
      const Eigen::VectorXd& c0 = c.safety().rampMismatch();
      for (int i : rows_a) worst_a = std::max(worst_a, std::abs(c.A().row(i).dot(qdot) - c.b()[i] - w * c0[i]));
      for (int i : rows_a) worst_c0 = std::max(worst_c0, std::abs(c0[i]));
    }
    EXPECT_FALSE(st.held);
    EXPECT_TRUE(qdot.allFinite());
    EXPECT_TRUE(isServed(c.health().state(fa)));
    const bool now_lost = !isServed(c.health().state(fb));
    lost += now_lost && !was_lost;
    reacquired += !now_lost && was_lost;
    recovering += c.health().state(fb) == FeatureState::Reacquiring;
    was_lost = now_lost;
    worst_step = std::max(worst_step, (qdot - last).cwiseAbs().maxCoeff());
    last = qdot;
    q += 1e-3 * qdot;
  }
  guard.release();
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_GE(lost, 2);
  EXPECT_GE(reacquired, 2);
  EXPECT_GT(recovering, 0);
  EXPECT_LT(worst_step, 0.05) << "rad/s in one cycle";
  EXPECT_GT(ramping, 100);
  EXPECT_LT(worst_a, 1e-8) << "m/s: the plane's rows during the ramps";
  std::printf("plane rows during the ramps: largest mismatch at a switch |c0| %.3g m/s, |A_a qdot - b_a - w_c c0| %.3g\n",
              worst_c0, worst_a);
}

// On the 7-DOF arm the barrel's spot drifts 0.33 m along the axis while its beam is steered
// back: the re-entering feature rejoins its path no faster than runtime.rejoin_speed along the
// surface (the targets' offset from the paths, differenced over a cycle), over rejoin_time at
// least, and (the bound binding) over longer than rejoin_time at least once. Also: the grazing
// beam before each loss steps qdot by no more than the ramp allows (0.098 rad/s before b was lost
// as soon as its loop closed near the singularity).
TEST(FeatureHealth, AFeatureRejoinsItsPathNoFasterThanTheRejoinSpeed) {
  const TaskFile tf = example("laser_leaves_barrel_iiwa");
  const Task& task = tf.task;
  Controller c(task);
  const int n = task.numJoints(), fb = task.featureIndex("b");
  const VirtualKinematicChain& fe = task.features[static_cast<std::size_t>(fb)];
  std::vector<int> rows_b;
  for (int i = 0; i < task.numConstraints(); ++i)
    if (task.constraints[static_cast<std::size_t>(i)].output.feature == fb) rows_b.push_back(i);
  ASSERT_EQ(rows_b.size(), 2u);
  auto offsets = [&](double t, Eigen::Vector2d& d) {  // target - path, along the surface (m)
    for (int j = 0; j < 2; ++j) {
      const Constraint& con = task.constraints[static_cast<std::size_t>(rows_b[static_cast<std::size_t>(j)])];
      double y = 0, ydot = 0;
      con.trajectory.evaluate(t, y, ydot);
      d[j] = (c.yd()[rows_b[static_cast<std::size_t>(j)]] - y) * fe.kind->surfaceScale(fe, con.output.coordinate);
    }
  };
  Eigen::VectorXd q = task.q0, qdot(n), last(n);
  (void)c.step(0.0, q, qdot);
  last = qdot;
  q += 1e-3 * qdot;
  bool was_served = true, rejoining = false;
  double rejoin_from = 0, worst_speed = 0, longest = 0, worst_step = 0, largest_gap = 0, worst_c0 = 0;
  int rejoins = 0;
  Eigen::Vector2d d_last = Eigen::Vector2d::Zero(), d;
  for (int k = 1; k <= 16000; ++k) {
    const double t = k * 1e-3;
    (void)c.step(t, q, qdot);
    const bool served = isServed(c.health().state(fb));
    if (served) {
      offsets(t, d);
      if (!was_served) {
        rejoining = true;
        rejoin_from = t;
        ++rejoins;
        largest_gap = std::max(largest_gap, d.norm());
      } else if (rejoining) {
        worst_speed = std::max(worst_speed, (d - d_last).norm() / 1e-3);
        if (d.norm() == 0.0) {
          rejoining = false;
          longest = std::max(longest, t - rejoin_from);
        }
      }
      d_last = d;
    } else {
      rejoining = false;
    }
    was_served = served;
    worst_step = std::max(worst_step, (qdot - last).cwiseAbs().maxCoeff());
    worst_c0 = std::max(worst_c0, c.safety().rampMismatch().cwiseAbs().maxCoeff());
    last = qdot;
    q += 1e-3 * qdot;
  }
  std::printf("largest mismatch of the plane's rows at a switch |c0| %.3g m/s\n", worst_c0);
  std::printf("%d rejoins, largest gap %.3f m, longest %.3f s, peak speed along the surface %.4f m/s (bound %.2f)\n",
              rejoins, largest_gap, longest, worst_speed, task.runtime.rejoin_speed);
  EXPECT_GE(rejoins, 2);
  EXPECT_GT(largest_gap, 0.2) << "m: the spot drifted along the axis";
  EXPECT_LE(worst_speed, task.runtime.rejoin_speed * (1 + 1e-3));
  EXPECT_GT(worst_speed, 0.5 * task.runtime.rejoin_speed);
  EXPECT_GT(longest, task.runtime.rejoin_time * 2);
  EXPECT_LT(worst_step, 0.02) << "rad/s in one cycle";
}

TEST(FeatureHealth, ARequiredFeatureHoldsTheRobotWithAControlledStop) {
  // The same path with b required: when b is lost the robot stops, decelerating at most at
  // its acceleration limits (10 rad/s^2 by default: 0.01 rad/s per cycle), never by a step.
  TaskFile tf = example("laser_leaves_barrel");
  tf.task.runtime.required = {tf.task.featureIndex("b")};
  Controller c(tf.task);
  const int n = tf.task.numJoints();
  Eigen::VectorXd q = tf.task.q0, qdot(n), last(n);
  (void)c.step(0.0, q, qdot);
  last = qdot;
  q += 1e-3 * qdot;
  int held = 0, a_held_by_robot = 0, b_own_cause = 0;
  double worst_while_held = 0;
  bool at_rest = false;
  const int fa = tf.task.featureIndex("a"), fb = tf.task.featureIndex("b");
  for (int k = 1; k <= 4000; ++k) {
    const CycleStatus st = c.step(k * 1e-3, q, qdot);
    if (st.held) {
      ++held;
      worst_while_held = std::max(worst_while_held, (qdot - last).cwiseAbs().maxCoeff());
      at_rest = at_rest || qdot.cwiseAbs().maxCoeff() == 0.0;
      // a, served on its own, is held with the robot and says why; b keeps its own cause.
      a_held_by_robot += c.health().state(fa) == FeatureState::Held && c.health().cause(fa) == LossCause::RobotHeld;
      const LossCause cb = c.health().cause(fb);
      b_own_cause += !isServed(c.health().state(fb)) && (cb == LossCause::Loop || cb == LossCause::BehindSensor);
    }
    last = qdot;
    q += 1e-3 * qdot;
  }
  EXPECT_GT(held, 0);
  EXPECT_EQ(a_held_by_robot, held);
  EXPECT_EQ(b_own_cause, held);
  EXPECT_TRUE(at_rest);
  EXPECT_LE(worst_while_held, 10.0 * 1e-3 * (1 + 1e-9));
}

}  // namespace
}  // namespace itasc::test
