// Robot kinematics against KDL (independent reference) and against finite differences.
#include <gtest/gtest.h>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include "alloc_counter.hpp"
#include "itasc/kinematics/urdf_loader.hpp"
#include "kdl_bridge.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

struct RobotCase {
  const char* file;
  int joints;
};

class KinematicsVsKdl : public ::testing::TestWithParam<RobotCase> {};

// The rotation vector against an independent reference (Eigen's AngleAxis, exact in angle
// and axis by construction): from 1e-12 rad through the small-angle series' bound
// (sin th = 1e-3) to pi, about random axes, to a few ulps of the angle.
TEST(RotationLog, EqualsAngleTimesAxisFromTinyAnglesToPi) {
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0, 1);
  std::vector<double> angles = {1e-12, 1e-9, 1e-6, 1e-4, 9.99e-4, 1e-3, 1.001e-3, 1e-2, 0.1, 1.0, 2.0, 3.0, M_PI - 1e-3, M_PI - 1e-7};
  for (int k = 0; k < 200; ++k) angles.push_back(std::pow(10.0, -12.0 + 12.5 * k / 199.0));
  for (const double th : angles) {
    if (th >= M_PI) continue;
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      const Eigen::Matrix3d R = Eigen::AngleAxisd(th, axis).toRotationMatrix();
      const Eigen::Vector3d w = rotationLog(R);
      // R carries rounding of ~1e-16 per entry: the angle is recovered to that, absolutely
      // (and relatively for small angles, where R - R^T carries it). Within 1e-6 of pi the
      // axis comes from the symmetric part, good to about 2e-7 (measured; no loop error is
      // ever near a half turn).
      const double tol = M_PI - th < 1e-2 ? 1e-6 : 4e-16 * std::max(1.0, th) + 4e-16 * th;
      EXPECT_LT((w - th * axis).norm(), std::max(tol, 1e-15 * th + 1e-30)) << "angle " << th;
    }
  }
}

TEST_P(KinematicsVsKdl, ForwardKinematicsAndJacobianEqualKdlOn1000RandomConfigurations) {
  const Robot robot = loadUrdf(sourceDir() + "/models/" + GetParam().file, "base_link", "flange");
  ASSERT_EQ(robot.numJoints(), GetParam().joints);
  RobotData data(robot);
  const KDL::Chain kc = toKdlChain(robot.chain());
  ASSERT_EQ(static_cast<int>(kc.getNrOfJoints()), robot.numJoints());
  KDL::ChainFkSolverPos_recursive fk(kc);
  KDL::ChainJntToJacSolver jac(kc);
  KDL::JntArray qk(kc.getNrOfJoints());
  KDL::Jacobian Jk(kc.getNrOfJoints());
  Matrix6X J(6, robot.numJoints());

  std::mt19937 rng(20261214);
  double worst_pose = 0, worst_jac = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const Eigen::VectorXd q = randomConfiguration(robot, rng);
    for (int i = 0; i < robot.numJoints(); ++i) qk(static_cast<unsigned>(i)) = q[i];
    forwardKinematics(robot, q, data);
    const Pose X = linkPose(data, robot.tipIndex());
    frameJacobian(robot, data, robot.tipIndex(), X.p, J);

    KDL::Frame Fk;
    ASSERT_GE(fk.JntToCart(qk, Fk), 0);
    ASSERT_GE(jac.JntToJac(qk, Jk), 0);
    const Pose Xk = fromKdl(Fk);
    Matrix6X Jref(6, robot.numJoints());
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < robot.numJoints(); ++c) Jref(r, c) = Jk(static_cast<unsigned>(r), static_cast<unsigned>(c));
    ASSERT_TRUE(matrixNear(X.p, Xk.p, 1e-12)) << "trial " << trial;
    ASSERT_TRUE(matrixNear(X.R, Xk.R, 1e-12)) << "trial " << trial;
    ASSERT_TRUE(matrixNear(J, Jref, 1e-12)) << "trial " << trial;
    worst_pose = std::max(worst_pose, (X.p - Xk.p).cwiseAbs().maxCoeff());
    worst_jac = std::max(worst_jac, (J - Jref).cwiseAbs().maxCoeff());
  }
  RecordProperty("worst_pose_error", std::to_string(worst_pose));
  RecordProperty("worst_jacobian_error", std::to_string(worst_jac));
}

// Central differences of FK, perturbed on SE(3): v = dp/dq, w = log(R(q+h) R(q-h)^T) / 2h.
TEST_P(KinematicsVsKdl, JacobianEqualsCentralFiniteDifferences) {
  const Robot robot = loadUrdf(sourceDir() + "/models/" + GetParam().file, "base_link", "flange");
  RobotData data(robot);
  const int n = robot.numJoints();
  Matrix6X J(6, n), Jfd(6, n);
  std::mt19937 rng(7);
  const double h = 1e-6;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = randomConfiguration(robot, rng);
    // A frame offset from the flange, to exercise the reference point.
    const Pose X_flange_frame{rotationFromRpy(0.3, -0.2, 0.1), Eigen::Vector3d(0.05, -0.02, 0.1)};
    forwardKinematics(robot, q, data);
    const Pose X = linkPose(data, robot.tipIndex()) * X_flange_frame;
    frameJacobian(robot, data, robot.tipIndex(), X.p, J);
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      forwardKinematics(robot, qp, data);
      const Pose Xp = linkPose(data, robot.tipIndex()) * X_flange_frame;
      forwardKinematics(robot, qm, data);
      const Pose Xm = linkPose(data, robot.tipIndex()) * X_flange_frame;
      Jfd.col(i).head<3>() = (Xp.p - Xm.p) / (2 * h);
      Jfd.col(i).tail<3>() = rotationLog(Xp.R * Xm.R.transpose()) / (2 * h);
    }
    ASSERT_TRUE(matrixNear(J, Jfd, 1e-6)) << "trial " << trial;
  }
}

TEST_P(KinematicsVsKdl, ForwardKinematicsAndJacobianAllocateNothing) {
  const Robot robot = loadUrdf(sourceDir() + "/models/" + GetParam().file, "base_link", "flange");
  RobotData data(robot);
  Matrix6X J(6, robot.numJoints());
  std::mt19937 rng(3);
  const Eigen::VectorXd q = randomConfiguration(robot, rng);
  AllocationGuard guard;
  for (int k = 0; k < 100; ++k) {
    forwardKinematics(robot, q, data);
    frameJacobian(robot, data, robot.tipIndex(), linkPose(data, robot.tipIndex()).p, J);
  }
  guard.release();
  EXPECT_EQ(guard.count(), 0u);
}

INSTANTIATE_TEST_SUITE_P(ShippedRobots, KinematicsVsKdl,
                         ::testing::Values(RobotCase{"puma560.urdf", 6}, RobotCase{"iiwa7.urdf", 7}),
                         [](const auto& info) { std::string n = info.param.file; return n.substr(0, n.find(".urdf")); });

TEST(Kinematics, TreeWithChosenBaseAndTipAgreesWithKdl) {
  const std::string file = sourceDir() + "/tests/data/good_tree.urdf";
  for (const char* tip : {"tip_a", "tip_b"}) {
    const Robot robot = loadUrdf(file, "", tip);
    RobotData data(robot);
    const KDL::Chain kc = toKdlChain(robot.chain());
    KDL::ChainFkSolverPos_recursive fk(kc);
    KDL::ChainJntToJacSolver jac(kc);
    std::mt19937 rng(11);
    for (int trial = 0; trial < 100; ++trial) {
      const Eigen::VectorXd q = randomConfiguration(robot, rng);
      KDL::JntArray qk(kc.getNrOfJoints());
      for (int i = 0; i < robot.numJoints(); ++i) qk(static_cast<unsigned>(i)) = q[i];
      KDL::Frame Fk;
      KDL::Jacobian Jk(kc.getNrOfJoints());
      fk.JntToCart(qk, Fk);
      jac.JntToJac(qk, Jk);
      forwardKinematics(robot, q, data);
      Matrix6X J(6, robot.numJoints());
      frameJacobian(robot, data, robot.tipIndex(), linkPose(data, robot.tipIndex()).p, J);
      EXPECT_TRUE(matrixNear(linkPose(data, robot.tipIndex()).p, fromKdl(Fk).p, 1e-12));
      EXPECT_TRUE(matrixNear(J, Jk.data, 1e-12));
    }
  }
}

TEST(Kinematics, ShippedRobotsDescribeTheirJoints) {
  const Robot puma = loadUrdf(sourceDir() + "/models/puma560.urdf");
  EXPECT_EQ(puma.numJoints(), 6);
  EXPECT_EQ(puma.tipLink(), "flange");
  EXPECT_EQ(puma.joints()[0].name, "joint1");
  EXPECT_TRUE(puma.joints()[0].limits.bounded);
  const Robot iiwa = loadUrdf(sourceDir() + "/models/iiwa7.urdf");
  EXPECT_EQ(iiwa.numJoints(), 7);
  // Home pose of the iiwa: straight up, flange at 0.36 + 0.42 + 0.40 + 0.126 m.
  RobotData d(iiwa);
  forwardKinematics(iiwa, Eigen::VectorXd::Zero(7), d);
  EXPECT_NEAR(linkPose(d, iiwa.tipIndex()).p.z(), 1.306, 1e-12);
}

}  // namespace
}  // namespace itasc::test
