// The closed-form loop closure of the laser features (laser_closure.hpp) against the
// independent reference, Gauss-Newton on the generic chain (makeConsistentIteratively,
// forwardKinematics, vkcJacobian and a fully pivoted LU), at seeded random states of the
// feature battery (laser mountings with uncertainty coordinates too), and end to end: a run of
// fig3 with the closed form equals one without it.
#include <gtest/gtest.h>

#include <Eigen/LU>

#include "itasc/runtime/controller.hpp"
#include "itasc/sim/simulator.hpp"
#include "itasc/task/laser_closure.hpp"
#include "task_fixtures.hpp"

namespace itasc::test {
namespace {

class LaserClosure : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    tf_ = taskFromYaml(allFeaturesYaml());
    generous_ = tf_.task;
    generous_.consistency.max_iterations = 100;
    f_ = tf_.task.featureIndex(GetParam());
    ASSERT_GE(f_, 0);
  }
  const VirtualKinematicChain& feature() const { return tf_.task.features[static_cast<std::size_t>(f_)]; }
  // A random (q, chi_u) near the scene's start where Gauss-Newton closes the loop from the
  // feature's initial guess; d holds that solution.
  bool randomState(std::mt19937& rng, Eigen::VectorXd& q, Eigen::VectorXd& chiu, RobotData& rd, LoopData& d) {
    const Task& t = tf_.task;
    for (int attempt = 0; attempt < 20; ++attempt) {
      drawNearStart(t, rng, q, chiu);
      forwardKinematics(t.robot, q, rd);
      d.chif = feature().initial;
      if (makeConsistentIteratively(generous_, f_, rd, chiu, d) == LoopStatus::Converged) return true;
    }
    return false;
  }
  TaskFile tf_;
  Task generous_;
  int f_ = -1;
};

TEST_P(LaserClosure, EqualsGaussNewtonAndComposesTheChainsFrames) {
  const Task& t = tf_.task;
  std::mt19937 rng(11);
  RobotData rd(t.robot);
  LoopData d(t, f_), fk(t, f_);
  ASSERT_TRUE(d.closed_form);
  Eigen::VectorXd q, chiu;
  std::uniform_real_distribution<double> u(-1, 1);
  double worst_chif = 0, worst_frame = 0;
  for (int trial = 0; trial < 300; ++trial) {
    ASSERT_TRUE(randomState(rng, q, chiu, rd, d)) << "trial " << trial;
    const Vector6 gauss_newton = d.chif;
    for (int i = 0; i < 6; ++i) d.chif[i] += 0.05 * u(rng);  // the previous chi_f: near, not at it
    ASSERT_EQ(makeConsistent(t, f_, rd, chiu, d), LoopStatus::Converged) << "trial " << trial;
    EXPECT_EQ(d.iterations, 0) << "closed form, trial " << trial;
    EXPECT_LE(d.residual, t.consistency.tolerance);
    worst_chif = std::max(worst_chif, (d.chif - gauss_newton).cwiseAbs().maxCoeff());
    // The frames it wrote are those forwardKinematics composes at its chi_f.
    fk.chif = d.chif;
    loopPoses(t, f_, rd, chiu, fk);
    for (std::size_t k = 0; k < d.vkc.X_W_frame.size(); ++k) {
      worst_frame = std::max(worst_frame, (d.vkc.X_W_frame[k].R - fk.vkc.X_W_frame[k].R).cwiseAbs().maxCoeff());
      worst_frame = std::max(worst_frame, (d.vkc.X_W_frame[k].p - fk.vkc.X_W_frame[k].p).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LT(worst_chif, 1e-11);
  EXPECT_LT(worst_frame, 1e-14);
  std::printf("[ closed   ] %s: |chi_f - Gauss-Newton's| <= %.2g, |frames - forwardKinematics'| <= %.2g\n",
              GetParam().c_str(), worst_chif, worst_frame);
}

TEST_P(LaserClosure, JacobianAndInverseEqualTheNumericalOnes) {
  const Task& t = tf_.task;
  std::mt19937 rng(12);
  RobotData rd(t.robot);
  LoopData d(t, f_);
  Eigen::VectorXd q, chiu;
  double worst_j = 0, worst_inv = 0;
  for (int trial = 0; trial < 300; ++trial) {
    ASSERT_TRUE(randomState(rng, q, chiu, rd, d)) << "trial " << trial;
    vkcJacobian(t, f_, d);
    const Matrix6 J = d.J_vkc;
    const Matrix6 ref = Eigen::FullPivLU<Matrix6>(J).inverse();
    ASSERT_TRUE(laserJacobians(feature(), d));
    const double cond = J.cwiseAbs().colwise().sum().maxCoeff() * ref.cwiseAbs().colwise().sum().maxCoeff();
    worst_j = std::max(worst_j, (d.J_vkc - J).cwiseAbs().maxCoeff() / J.cwiseAbs().maxCoeff());
    worst_inv = std::max(worst_inv, (d.Jinv - ref).cwiseAbs().maxCoeff() / (1e-14 * cond * ref.cwiseAbs().maxCoeff()));
  }
  EXPECT_LT(worst_j, 1e-14);
  EXPECT_LT(worst_inv, 1.0);
  std::printf("[ closed   ] %s: J_vkc to %.2g of |J|; J_vkc^-1 to %.2g of 1e-14 cond |J^-1| (LU)\n", GetParam().c_str(),
              worst_j, worst_inv);
}

// The rows the Controller asks for (LoopData::m_rows, h_rows) equal those of the full products;
// the distance's row alone (H) comes from laserDistanceRow.
TEST_P(LaserClosure, NarrowedRowsOfMqAndMuEqualTheFullProducts) {
  const Task& t = tf_.task;
  std::mt19937 rng(14);
  RobotData rd(t.robot);
  LoopData full(t, f_), part(t, f_);
  part.m_rows = 0x03;  // x and y (alpha): the constraints' outputs
  part.h_rows = 0x20;  // z: the distance
  Eigen::VectorXd q, chiu;
  double worst = 0, worst_fd = 0;
  for (int trial = 0; trial < 200; ++trial) {
    ASSERT_TRUE(randomState(rng, q, chiu, rd, full));
    part.chif = full.chif;
    ASSERT_EQ(makeConsistent(t, f_, rd, chiu, full), LoopStatus::Converged);
    ASSERT_EQ(makeConsistent(t, f_, rd, chiu, part), LoopStatus::Converged);
    ASSERT_FALSE(isFailure(loopJacobians(t, f_, rd, full)));
    ASSERT_FALSE(isFailure(loopJacobians(t, f_, rd, part, LoopParts::UncertaintyOnly)));
    const double scale = full.Mu.cwiseAbs().maxCoeff();
    worst = std::max(worst, (part.Mu.row(5) - full.Mu.row(5)).cwiseAbs().maxCoeff() / scale);
    // The distance's row (H) against central differences of the closed loop's z.
    for (int i = 0; i < t.numUncertain(); ++i) {
      const double h = 1e-6;
      LoopData fd(t, f_);
      Eigen::VectorXd up = chiu, um = chiu;
      up[i] += h;
      um[i] -= h;
      fd.chif = part.chif;
      ASSERT_EQ(makeConsistent(t, f_, rd, up, fd), LoopStatus::Converged);
      const double zp = fd.chif[5];
      fd.chif = part.chif;
      ASSERT_EQ(makeConsistent(t, f_, rd, um, fd), LoopStatus::Converged);
      worst_fd = std::max(worst_fd, std::abs((zp - fd.chif[5]) / (2 * h) - part.Mu(5, i)));
    }
    ASSERT_FALSE(isFailure(loopJacobians(t, f_, rd, part)));
    for (int i : {0, 1}) {
      worst = std::max(worst, (part.Mq.row(i) - full.Mq.row(i)).cwiseAbs().maxCoeff() / full.Mq.cwiseAbs().maxCoeff());
      worst = std::max(worst, (part.Mu.row(i) - full.Mu.row(i)).cwiseAbs().maxCoeff() / scale);
    }
  }
  EXPECT_LT(worst, 1e-13);
  EXPECT_LT(worst_fd, 1e-6);
  std::printf("[ closed   ] %s: narrowed rows of M_q, M_u equal the full products to %.2g of their largest entry; "
              "H (z row) equals central differences to %.2g\n",
              GetParam().c_str(), worst, worst_fd);
}

// Along a smooth motion the angles are moved by the arcsine series of their changes, with an
// atan2 every 1000 closures: equal to the angles computed afresh at every closure.
TEST_P(LaserClosure, AnglesMovedByTheirChangesEqualTheAnglesAfresh) {
  const Task& t = tf_.task;
  RobotData rd(t.robot);
  LoopData moved(t, f_), afresh(t, f_);
  const Eigen::VectorXd chiu = t.uncertaintyValues();
  double worst = 0;
  for (int k = 0; k < 2500; ++k) {
    Eigen::VectorXd q = t.q0;
    for (int i = 0; i < t.numJoints(); ++i) q[i] += 0.05 * std::sin(1e-3 * k * (1 + 0.3 * i));
    forwardKinematics(t.robot, q, rd);
    if (k == 0) {
      moved.chif = afresh.chif = feature().initial;
      ASSERT_EQ(makeConsistentIteratively(generous_, f_, rd, chiu, moved), LoopStatus::Converged);
      afresh.chif = moved.chif;
    }
    ASSERT_EQ(makeConsistent(t, f_, rd, chiu, moved), LoopStatus::Converged) << k;
    afresh.angle_steps = -1;  // atan2 every time
    ASSERT_EQ(makeConsistent(t, f_, rd, chiu, afresh), LoopStatus::Converged) << k;
    worst = std::max(worst, (moved.chif - afresh.chif).cwiseAbs().maxCoeff());
  }
  EXPECT_EQ(moved.angle_steps, 497) << "changes below 1e-3 rad: atan2 at closures 0, 1001, 2002";
  EXPECT_LT(worst, 1e-13);
  std::printf("[ closed   ] %s: angles by their changes over 2500 closures equal atan2's to %.2g rad\n",
              GetParam().c_str(), worst);
}

// Of the two X-Y-Z branches and the turns by 2 pi, the closed form keeps the one of the
// previous chi_f, as Gauss-Newton from there does.
TEST_P(LaserClosure, KeepsTheEulerBranchAndTurnOfThePreviousChif) {
  const Task& t = tf_.task;
  std::mt19937 rng(13);
  RobotData rd(t.robot);
  LoopData d(t, f_), gn(t, f_);
  Eigen::VectorXd q, chiu;
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    ASSERT_TRUE(randomState(rng, q, chiu, rd, d));
    const Vector6 base = d.chif;
    for (int variant = 0; variant < 4; ++variant) {
      Vector6 target = base;
      if (variant == 1) target[2] += 2 * M_PI;
      if (variant == 2) target[4] -= 4 * M_PI;
      if (variant == 3) {  // the other branch: (phi + pi, pi - theta, psi + pi)
        target[2] += M_PI;
        target[3] = M_PI - target[3];
        target[4] += M_PI;
      }
      Vector6 start = target;
      for (int i = 0; i < 6; ++i) start[i] += 0.01 * u(rng);
      d.chif = start;
      ASSERT_TRUE(closeLaserLoop(feature(), t.consistency.tolerance, d));
      EXPECT_TRUE(matrixNear(d.chif, target, 1e-11)) << "trial " << trial << ", variant " << variant;
      gn.chif = start;
      ASSERT_EQ(makeConsistentIteratively(generous_, f_, rd, chiu, gn), LoopStatus::Converged);
      EXPECT_TRUE(matrixNear(d.chif, gn.chif, 1e-11)) << "as Gauss-Newton, trial " << trial << ", variant " << variant;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(EveryLaserFeature, LaserClosure, ::testing::Values("a", "b"),
                         [](const auto& info) { return info.param; });

// Where the closed form does not apply it declines and Gauss-Newton decides, as without it.
TEST(LaserClosureFallback, MissesAndBackFacesAreLeftToTheIterations) {
  TaskFile tf = taskFromYaml(allFeaturesYaml());
  const Task& t = tf.task;
  struct Case {
    const char* what;
    const char* feature;
    double dq0;          // turn of joint 1
    int u = -1;          // uncertainty coordinate moved
    double value = 0;
  };
  const Case cases[] = {
      {"beam beside the barrel", "b", 0.8},
      {"laser inside the barrel", "b", 0.0, t.uncertaintyIndex("xu_b"), 0.55},
      {"laser below the plane", "a", 0.0, t.uncertaintyIndex("h_a"), 2.0},
      {"a non-finite theta in chi_f", "a", 0.0, -2, 0.0},
  };
  for (const Case& c : cases) {
    const int f = t.featureIndex(c.feature);
    Eigen::VectorXd q = t.q0, chiu = t.uncertaintyValues();
    q[0] += c.dq0;
    if (c.u >= 0) chiu[c.u] = c.value;
    RobotData rd(t.robot);
    forwardKinematics(t.robot, q, rd);
    LoopData d(t, f), gn(t, f);
    if (c.u == -2) d.chif[3] = gn.chif[3] = std::numeric_limits<double>::quiet_NaN();
    loopPoses(t, f, rd, chiu, d);
    const Vector6 before = d.chif;
    EXPECT_FALSE(closeLaserLoop(t.features[static_cast<std::size_t>(f)], t.consistency.tolerance, d)) << c.what;
    EXPECT_TRUE(d.chif.cwiseEqual(before).count() + d.chif.array().isNaN().count() == 6) << c.what;
    const LoopStatus s = makeConsistent(t, f, rd, chiu, d);
    EXPECT_TRUE(isFailure(s)) << c.what << ": " << toString(s);
    EXPECT_EQ(s, makeConsistentIteratively(t, f, rd, chiu, gn)) << c.what;
    EXPECT_TRUE(d.chif.cwiseEqual(gn.chif).count() + d.chif.array().isNaN().count() == 6) << c.what;
  }
}

// End to end: 3 s of fig3 (estimation, fading, second-order terms when due) with the closed form
// and with Gauss-Newton only, iterated to rounding (tolerance 1e-15), give the same commands and
// estimates. At the default tolerance 1e-12 Gauss-Newton's own error shows (2e-5 rad/s, 9e-7 in
// the estimate, through the finite-difference Hessians of the transient); at 1e-13 and 1e-14 it
// shrinks with the tolerance.
TEST(LaserClosureRun, Fig3EqualsTheRunWithGaussNewtonOnly) {
  TaskFile tf = loadTaskFile(sourceDir() + "/examples/fig3_plane_barrel_paper_ekf.yaml");
  tf.simulation.duration = 3.0;
  struct Trace {
    std::vector<Eigen::VectorXd> qdot, mean;
  };
  auto run = [&](bool closed_form) {
    Task task = tf.task;
    task.consistency.closed_form = closed_form;
    if (!closed_form) task.consistency.tolerance = 1e-15;  // Gauss-Newton to rounding
    Simulator sim(task, tf.simulation);
    Trace tr;
    sim.run([&](const StepRecord& r) {
      tr.qdot.push_back(*r.qdot);
      tr.mean.push_back(sim.controller().estimator()->mean());
    });
    return tr;
  };
  auto compare = [&](const char* what) {
    const Trace a = run(true), b = run(false);
    ASSERT_EQ(a.qdot.size(), b.qdot.size());
    double dqdot = 0, dmean = 0;
    for (std::size_t k = 0; k < a.qdot.size(); ++k) {
      dqdot = std::max(dqdot, (a.qdot[k] - b.qdot[k]).cwiseAbs().maxCoeff());
      dmean = std::max(dmean, (a.mean[k] - b.mean[k]).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(dqdot, 1e-7) << what;
    EXPECT_LT(dmean, 1e-8) << what;
    std::printf("[ closed   ] fig3%s, 3 s: |qdot - Gauss-Newton run's| <= %.2g rad/s, |estimate - its| <= %.2g\n", what,
                dqdot, dmean);
  };
  compare("");
}

// A measurement of an angle (the simulator senses distances only, so the Controller is fed
// here: the robot's path and distances of a fig3 run, and readings of the barrel's alpha and of
// laser a's phi): the closure before the update then writes the angles too, and the run equals
// one with Gauss-Newton only.
TEST(LaserClosureRun, MeasuredAnglesAreClosedBeforeTheUpdate) {
  TaskFile tf = loadTaskFile(sourceDir() + "/examples/fig3_plane_barrel_paper_ekf.yaml");
  tf.simulation.duration = 1.0;
  struct Input {
    double t;
    Eigen::VectorXd q, z;
  };
  std::vector<Input> inputs;
  {
    Simulator sim(tf.task, tf.simulation);
    sim.run([&](const StepRecord& r) { inputs.push_back({r.t, *r.q_meas, *r.z}); });
  }
  Task task = tf.task;
  for (const char* of : {"b.alpha", "a.phi"}) {
    Measurement m;
    m.name = of;
    m.feature = task.featureIndex(std::string(of, 1));
    m.coordinate = task.features[static_cast<std::size_t>(m.feature)].coordinateIndex(of + 2);
    m.sigma = 0.01;
    m.min_range = -10;
    m.max_range = 10;
    task.measurements.push_back(m);
  }
  Task iterative = task;
  iterative.consistency.closed_form = false;
  iterative.consistency.tolerance = 1e-15;
  Controller closed(task), reference(iterative);
  Eigen::VectorXd z(4), qa(task.numJoints()), qb(task.numJoints());
  double dqdot = 0, dmean = 0;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    // readings: the distances, and angles near the model's (the reference loop's, offset)
    z << inputs[k].z[0], inputs[k].z[1], reference.chif(1)[1] + 2e-3 * std::sin(0.01 * k),
        reference.chif(0)[2] - 1e-3 * std::cos(0.01 * k);
    (void)closed.step(inputs[k].t, inputs[k].q, z, qa);
    (void)reference.step(inputs[k].t, inputs[k].q, z, qb);
    dqdot = std::max(dqdot, (qa - qb).cwiseAbs().maxCoeff());
    dmean = std::max(dmean, (closed.estimator()->mean() - reference.estimator()->mean()).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(dqdot, 1e-7);
  EXPECT_LT(dmean, 1e-8);
  std::printf("[ closed   ] fig3 with alpha and phi measured, 1 s: |qdot - Gauss-Newton's| <= %.2g rad/s, "
              "|estimate - its| <= %.2g\n", dqdot, dmean);
}

}  // namespace
}  // namespace itasc::test
