// The URDF corpus (tests/data/good_*.urdf, written for itasc): every valid file loads, and its
// kinematics agree with KDL (with mimic couplings applied by hand) and with closed forms.
// Mimic joints: FK and Jacobian against finite differences, folded limits, bad mimics refused.
#include <gtest/gtest.h>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include "alloc_counter.hpp"
#include "itasc/error.hpp"
#include "itasc/io/task_describe.hpp"
#include "itasc/kinematics/urdf_loader.hpp"
#include "kdl_bridge.hpp"
#include "task_fixtures.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

std::string dataFile(const std::string& name) { return sourceDir() + "/tests/data/" + name; }

/// FK of every link and the tip Jacobian against KDL on `trials` random configurations. KDL's
/// chain has a joint for every moving segment (mimic joints too): its q is expanded by hand,
/// q_k = multiplier_k q[coordinate_k] + offset_k, and its columns are summed into the
/// coordinates', J[:, coordinate_k] += multiplier_k J_kdl[:, k].
void expectAgreesWithKdl(const Robot& robot, int trials, std::uint32_t seed) {
  const PrimitiveChain& chain = robot.chain();
  const KDL::Chain kc = toKdlChain(chain);
  KDL::ChainFkSolverPos_recursive fk(kc);
  KDL::ChainJntToJacSolver jac(kc);
  const unsigned nk = kc.getNrOfJoints();
  KDL::JntArray qk(nk);
  KDL::Jacobian Jk(nk);
  RobotData data(robot);
  const int n = robot.numJoints();
  Matrix6X J(6, n), Jref(6, n);
  std::mt19937 rng(seed);
  for (int trial = 0; trial < trials; ++trial) {
    const Eigen::VectorXd q = randomConfiguration(robot, rng);
    unsigned j = 0;
    for (int k = 0; k < chain.size(); ++k)
      if (chain[k].type != MotionType::Fixed) qk(j++) = chain[k].multiplier * q[chain[k].coordinate] + chain[k].offset;
    ASSERT_EQ(j, nk);
    forwardKinematics(robot, q, data);
    for (int k = 0; k < chain.size(); ++k) {
      KDL::Frame Fk;
      ASSERT_GE(fk.JntToCart(qk, Fk, k + 1), 0);
      const Pose Xk = fromKdl(Fk);
      ASSERT_TRUE(matrixNear(linkPose(data, k).p, Xk.p, 1e-12)) << "link " << robot.segmentLink(k) << ", trial " << trial;
      ASSERT_TRUE(matrixNear(linkPose(data, k).R, Xk.R, 1e-12)) << "link " << robot.segmentLink(k) << ", trial " << trial;
    }
    frameJacobian(robot, data, robot.tipIndex(), linkPose(data, robot.tipIndex()).p, J);
    ASSERT_GE(jac.JntToJac(qk, Jk), 0);
    Jref.setZero();
    j = 0;
    for (int k = 0; k < chain.size(); ++k)
      if (chain[k].type != MotionType::Fixed) {
        for (int r = 0; r < 6; ++r) Jref(r, chain[k].coordinate) += chain[k].multiplier * Jk(static_cast<unsigned>(r), j);
        ++j;
      }
    ASSERT_TRUE(matrixNear(J, Jref, 1e-12)) << "trial " << trial;
  }
}

/// The tip Jacobian (of a frame offset from the tip) against central differences of FK,
/// perturbed on SE(3) as in test_kinematics.cpp.
void expectJacobianEqualsFiniteDifferences(const Robot& robot, int trials) {
  RobotData data(robot);
  const int n = robot.numJoints();
  Matrix6X J(6, n), Jfd(6, n);
  const Pose X_tip_frame{rotationFromRpy(0.3, -0.2, 0.1), Eigen::Vector3d(0.05, -0.02, 0.1)};
  std::mt19937 rng(17);
  const double h = 1e-6;
  for (int trial = 0; trial < trials; ++trial) {
    const Eigen::VectorXd q = randomConfiguration(robot, rng);
    forwardKinematics(robot, q, data);
    const Pose X = linkPose(data, robot.tipIndex()) * X_tip_frame;
    frameJacobian(robot, data, robot.tipIndex(), X.p, J);
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      forwardKinematics(robot, qp, data);
      const Pose Xp = linkPose(data, robot.tipIndex()) * X_tip_frame;
      forwardKinematics(robot, qm, data);
      const Pose Xm = linkPose(data, robot.tipIndex()) * X_tip_frame;
      Jfd.col(i).head<3>() = (Xp.p - Xm.p) / (2 * h);
      Jfd.col(i).tail<3>() = rotationLog(Xp.R * Xm.R.transpose()) / (2 * h);
    }
    ASSERT_TRUE(matrixNear(J, Jfd, 1e-6)) << "trial " << trial;
  }
}

/// `f` throws a ConfigError whose message holds every fragment.
template <typename F>
void expectConfigError(F f, const std::vector<std::string>& fragments) {
  try {
    f();
    ADD_FAILURE() << "no error; expected: " << fragments.front();
  } catch (const ConfigError& e) {
    for (const auto& s : fragments) EXPECT_NE(std::string(e.what()).find(s), std::string::npos) << e.what();
  }
}

// --- the corpus -------------------------------------------------------------------------------

TEST(UrdfCorpus, VelocityZeroIsNoLimitOnTheChainAndIgnoredElsewhere) {
  const std::string file = dataFile("good_velocity_zero.urdf");
  const Robot robot = loadUrdf(file, "base", "tool");
  ASSERT_EQ(robot.numJoints(), 2);
  EXPECT_EQ(robot.joints()[0].limits.velocity, 1.5);
  EXPECT_FALSE(hasVelocityLimit(robot.joints()[1].limits));  // continuous j2, velocity="0"
  const auto w = robot.warnings();
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find(file + ":22: joint 'j2' has no velocity limit"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("robot.velocity_limits"), std::string::npos) << w[0];
  expectAgreesWithKdl(robot, 100, 1);
  // Closed form at q = (q1, q2): tool = Tz(0.1) Rz(q1) Tz(0.3) Ry(q2) Tx(0.2).
  RobotData d(robot);
  const double q1 = 0.7, q2 = -0.4;
  forwardKinematics(robot, Eigen::Vector2d(q1, q2), d);
  const Eigen::Vector3d p(0.2 * std::cos(q2) * std::cos(q1), 0.2 * std::cos(q2) * std::sin(q1), 0.4 - 0.2 * std::sin(q2));
  EXPECT_TRUE(matrixNear(linkPose(d, robot.tipIndex()).p, p, 1e-15));
  // The finger off the chain (velocity 0) is accepted: a chain to it has one joint, and the
  // warning names it.
  const Robot finger = loadUrdf(file, "base", "finger");
  EXPECT_EQ(finger.numJoints(), 2);
}

TEST(UrdfCorpus, TheTaskFileSetsTheVelocityLimitsAndCheckWarnsWithoutThem) {
  const std::string task = R"(
robot:
  urdf: ../tests/data/good_velocity_zero.urdf
  tip: tool
  q0: [0.1, 0.2]%s
objects:
  target: {frame: [{xyz: [0.1, 0.0, 0.5]}]}
  tool: {parent: tool}
features:
  p: {type: point_to_point, o1: target, o2: tool}
constraints:
  - {output: p.distance, trajectory: 0.1}
)";
  char with[1024], without[1024];
  std::snprintf(with, sizeof with, task.c_str(), "\n  velocity_limits: [1.0, 3.0]");
  std::snprintf(without, sizeof without, task.c_str(), "");
  const TaskFile bare = taskFromYaml(without);
  const std::string text = describeTask(bare);
  EXPECT_NE(text.find("j2: q0 = 0.2, weight 1, velocity limit none"), std::string::npos) << text;
  EXPECT_NE(text.find("warning: " + sourceDir() + "/tests/data/good_velocity_zero.urdf:22: joint 'j2' has no velocity limit"),
            std::string::npos)
      << text;
  const TaskFile set = taskFromYaml(with);
  EXPECT_EQ(set.task.robot.joints()[0].limits.velocity, 1.0);
  EXPECT_EQ(set.task.robot.joints()[1].limits.velocity, 3.0);
  EXPECT_TRUE(set.task.robot.warnings().empty());
  EXPECT_EQ(describeTask(set).find("warning"), std::string::npos) << describeTask(set);
  char bad[1024];
  std::snprintf(bad, sizeof bad, task.c_str(), "\n  velocity_limits: [1.0, 0]");
  expectConfigError([&] { (void)taskFromYaml(bad); }, {"<test>:6: robot.velocity_limits[1]: must be positive, got 0"});
  std::snprintf(bad, sizeof bad, task.c_str(), "\n  velocity_limits: [1.0]");
  expectConfigError([&] { (void)taskFromYaml(bad); }, {"robot.velocity_limits: expected a list of 2 numbers, got 1"});
}

TEST(UrdfCorpus, FloatingJointsOffTheChainAreAcceptedAndOnItNamed) {
  const std::string file = dataFile("good_floating_off_chain.urdf");
  const Robot robot = loadUrdf(file, "base_link", "tool");
  ASSERT_EQ(robot.numJoints(), 2);
  expectAgreesWithKdl(robot, 100, 2);
  RobotData d(robot);
  const double q1 = -1.1, q2 = 0.3;  // tool = Tz(0.2) Rz(q1) Tx(0.1 + q2)
  forwardKinematics(robot, Eigen::Vector2d(q1, q2), d);
  EXPECT_TRUE(matrixNear(linkPose(d, robot.tipIndex()).p,
                         Eigen::Vector3d((0.1 + q2) * std::cos(q1), (0.1 + q2) * std::sin(q1), 0.2), 1e-15));
  expectConfigError([&] { (void)loadUrdf(file, "world", "tool"); },
                    {file + ":16: joint 'odom' is floating and lies on the chain from 'world' to 'tool'",
                     "must be revolute, continuous, prismatic or fixed"});
}

TEST(UrdfCorpus, PlanarJointAboveTheBaseIsAcceptedAndOnTheChainNamed) {
  const std::string file = dataFile("good_planar_above_base.urdf");
  const Robot robot = loadUrdf(file, "arm_base", "tool");
  ASSERT_EQ(robot.numJoints(), 2);
  expectAgreesWithKdl(robot, 100, 3);
  RobotData d(robot);
  const double q1 = 0.4, q2 = -0.9;
  forwardKinematics(robot, Eigen::Vector2d(q1, q2), d);
  const Eigen::Vector3d p(0.3 * std::cos(q1) + 0.25 * std::cos(q1 + q2), 0, -0.3 * std::sin(q1) - 0.25 * std::sin(q1 + q2));
  EXPECT_TRUE(matrixNear(linkPose(d, robot.tipIndex()).p, p, 1e-15));
  expectConfigError([&] { (void)loadUrdf(file, "odom", "tool"); }, {file + ":17: joint 'base_planar' is planar and lies on the chain"});
  expectConfigError([&] { (void)loadUrdf(file); }, {file + ":17: joint 'base_planar' is planar"});  // the root is odom
}

TEST(UrdfCorpus, ContinuousJointsWithoutLimitsAreUnboundedWithoutVelocityLimit) {
  const std::string file = dataFile("good_continuous_no_limits.urdf");
  const Robot robot = loadUrdf(file);
  ASSERT_EQ(robot.numJoints(), 2);
  for (const auto& j : robot.joints()) {
    EXPECT_FALSE(j.limits.bounded) << j.name;
    EXPECT_FALSE(hasVelocityLimit(j.limits)) << j.name;
  }
  const auto w = robot.warnings();
  ASSERT_EQ(w.size(), 2u);
  EXPECT_NE(w[0].find(file + ":12: joint 'spin'"), std::string::npos) << w[0];
  EXPECT_NE(w[1].find(file + ":18: joint 'tilt'"), std::string::npos) << w[1];
  expectAgreesWithKdl(robot, 100, 4);
  expectJacobianEqualsFiniteDifferences(robot, 20);
}

TEST(UrdfCorpus, PackageMeshesVisualsAndInertiasAreIgnored) {
  const Robot robot = loadUrdf(dataFile("good_package_meshes.urdf"));
  ASSERT_EQ(robot.numJoints(), 3);
  EXPECT_EQ(robot.tipLink(), "flange");
  EXPECT_TRUE(robot.warnings().empty());
  expectAgreesWithKdl(robot, 100, 5);
}

TEST(UrdfCorpus, TransmissionGazeboAndRos2ControlTagsAreIgnored) {
  const Robot robot = loadUrdf(dataFile("good_transmission_gazebo.urdf"));
  ASSERT_EQ(robot.numJoints(), 2);
  EXPECT_EQ(robot.joints()[1].name, "j2");
  expectAgreesWithKdl(robot, 100, 6);
}

// --- mimic joints -------------------------------------------------------------------------------

TEST(UrdfMimic, MimicJointsFollowTheirMastersAndAreNotJointCoordinates) {
  const Robot robot = loadUrdf(dataFile("good_mimic.urdf"), "base", "tool");
  ASSERT_EQ(robot.numJoints(), 3);
  EXPECT_EQ(robot.joints()[0].name, "j1");
  EXPECT_EQ(robot.joints()[1].name, "j3");
  EXPECT_EQ(robot.joints()[2].name, "j5");
  ASSERT_EQ(robot.couplings().size(), 3u);
  const auto& c = robot.couplings();
  EXPECT_EQ(c[0].joint, "j2");
  EXPECT_EQ(c[0].master, 0);
  EXPECT_EQ(c[0].multiplier, -0.5);
  EXPECT_EQ(c[0].offset, 0.1);
  EXPECT_EQ(c[1].joint, "j4");  // a mimic of a mimic, resolved: 2 (-0.5 q1 + 0.1) - 0.3
  EXPECT_EQ(c[1].master, 0);
  EXPECT_EQ(c[1].multiplier, -1.0);
  EXPECT_NEAR(c[1].offset, -0.1, 1e-16);
  EXPECT_EQ(c[2].joint, "j6");
  EXPECT_EQ(c[2].master, 1);
  EXPECT_EQ(c[2].multiplier, 1.0);
  EXPECT_EQ(c[2].offset, 0.0);
  EXPECT_TRUE(robot.chain().hasCouplings());
  // Segment names stay those of the URDF: 6 moving joints and the fixed tool joint.
  EXPECT_EQ(robot.chain().size(), 7);
  EXPECT_EQ(robot.segmentJoint(3), "j4");
}

TEST(UrdfMimic, LimitsOfAMimicAreFoldedIntoItsMaster) {
  const Robot robot = loadUrdf(dataFile("good_mimic.urdf"), "base", "tool");
  const JointLimits& l1 = robot.joints()[0].limits;
  EXPECT_TRUE(l1.bounded);
  EXPECT_EQ(l1.lower, -2.0);                   // its own
  EXPECT_EQ(l1.upper, (-0.8 - 0.1) / -0.5);    // from j2: -0.5 q1 + 0.1 >= -0.8
  EXPECT_EQ(l1.velocity, 0.5 / 0.5);           // from j2: 0.5 |qdot1| <= 0.5
  const JointLimits& l3 = robot.joints()[1].limits;
  EXPECT_EQ(l3.lower, 0.0);
  EXPECT_EQ(l3.upper, 0.3);                    // its own; j6's [0, 1] is wider
  EXPECT_EQ(l3.velocity, 0.1);                 // from j6
  EXPECT_FALSE(robot.joints()[2].limits.bounded);
}

TEST(UrdfMimic, ForwardKinematicsAndJacobianEqualKdlWithTheCouplingByHand) {
  const Robot robot = loadUrdf(dataFile("good_mimic.urdf"), "base", "tool");
  expectAgreesWithKdl(robot, 1000, 7);
}

TEST(UrdfMimic, JacobianEqualsCentralFiniteDifferences) {
  expectJacobianEqualsFiniteDifferences(loadUrdf(dataFile("good_mimic.urdf"), "base", "tool"), 200);
}

TEST(UrdfMimic, ForwardKinematicsAndJacobianAllocateNothing) {
  const Robot robot = loadUrdf(dataFile("good_mimic.urdf"), "base", "tool");
  RobotData data(robot);
  Matrix6X J(6, robot.numJoints());
  const Eigen::Vector3d q(0.3, 0.1, -0.5);
  const Eigen::VectorXd qx = q;
  AllocationGuard guard;
  for (int k = 0; k < 100; ++k) {
    forwardKinematics(robot, qx, data);
    frameJacobian(robot, data, robot.tipIndex(), linkPose(data, robot.tipIndex()).p, J);
  }
  guard.release();
  EXPECT_EQ(guard.count(), 0u);
}

TEST(UrdfMimic, DescribeListsTheCouplings) {
  const std::string text = describeRobot(loadUrdf(dataFile("good_mimic.urdf"), "base", "tool"));
  EXPECT_NE(text.find("  j2 = -0.5 * j1 + 0.1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("  j6 = 1 * j3 + 0\n"), std::string::npos) << text;
  EXPECT_NE(text.find("warning: "), std::string::npos) << text;  // j5: no velocity limit
}

TEST(UrdfMimic, BadMimicsAreNamedWithFileLineAndJoint) {
  const std::string missing = dataFile("bad_mimic_missing_master.urdf");
  expectConfigError([&] { (void)loadUrdf(missing); },
                    {missing + ":21: joint 'joint2' <mimic>: the joint it follows, 'ghost', is not defined"});
  const std::string off = dataFile("bad_mimic_master_off_chain.urdf");
  expectConfigError([&] { (void)loadUrdf(off, "", "tool"); },
                    {off + ":30: joint 'joint2' <mimic>: it follows joint 'finger_joint', which is not on the chain from 'base' to 'tool'"});
  const std::string cycle = dataFile("bad_mimic_cycle.urdf");
  expectConfigError([&] { (void)loadUrdf(cycle); },
                    {cycle + ":14: joint 'joint1' <mimic>: the mimic joints form a cycle (joint1 -> joint2 -> joint1)"});
  // The master off the chain is fine where the mimic is off the chain too: the chain to the finger.
  EXPECT_EQ(loadUrdf(off, "", "finger").numJoints(), 2);
}

// A two-joint chain whose second joint carries `mimic` (and `limit2` as its limits).
std::string mimicUrdf(const std::string& joint1_type, const std::string& mimic, const std::string& limit2) {
  return R"(<robot name="m">
  <link name="base"/><link name="l1"/><link name="l2"/>
  <joint name="a" type=")" + joint1_type + R"(">
    <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/>
  </joint>
  <joint name="b" type="revolute">
    <parent link="l1"/><child link="l2"/><axis xyz="0 1 0"/>
    )" + limit2 + R"(
    )" + mimic + R"(
  </joint>
</robot>
)";
}

TEST(UrdfMimic, MimicsOfFixedJointsAndImpossibleLimitsAreRefused) {
  const std::string lim = R"(<limit lower="-1" upper="1" velocity="1" effort="1"/>)";
  expectConfigError([&] { (void)parseUrdf(mimicUrdf("fixed", R"(<mimic joint="a"/>)", lim), "<mem>"); },
                    {"<mem>:10: joint 'b' <mimic>: it follows joint 'a', a fixed joint"});
  // b = 2 a + 5 within [-1, 1] needs a in [-3, -2], outside a's [-1, 1].
  expectConfigError([&] { (void)parseUrdf(mimicUrdf("revolute", R"(<mimic joint="a" multiplier="2" offset="5"/>)", lim), "<mem>"); },
                    {"<mem>:10: joint 'b' <mimic>: its limits [-1, 1] need joint 'a' within [-3, -2]"});
  expectConfigError([&] { (void)parseUrdf(mimicUrdf("revolute", R"(<mimic joint="a" multiplier="0" offset="5"/>)", lim), "<mem>"); },
                    {"<mem>:10: joint 'b' <mimic>: with multiplier 0 it stays at 5, outside its limits [-1, 1]"});
  expectConfigError([&] { (void)parseUrdf(mimicUrdf("revolute", R"(<mimic multiplier="2"/>)", lim), "<mem>"); },
                    {"<mem>:10: joint 'b' <mimic> has no joint attribute"});
  expectConfigError([&] { (void)parseUrdf(mimicUrdf("revolute", R"(<mimic joint="a" multiplier="two"/>)", lim), "<mem>"); },
                    {"<mem>:10: joint 'b' <mimic>: attribute multiplier: 'two' is not a number"});
  // A mimic with multiplier 0 inside its limits is a constant joint: the master is free.
  const Robot r = parseUrdf(mimicUrdf("revolute", R"(<mimic joint="a" multiplier="0" offset="0.5"/>)", lim), "<mem>");
  EXPECT_EQ(r.numJoints(), 1);
  EXPECT_EQ(r.joints()[0].limits.upper, 1.0);
}

TEST(UrdfMimic, AMimicIsNoJointOutputOfATaskFile) {
  const std::string task = R"(
robot:
  urdf: ../tests/data/good_mimic.urdf
  tip: tool
  q0: [0.1, 0.1, 0.0]
objects:
  target: {frame: [{xyz: [0.1, 0.0, 0.5]}]}
  tool: {parent: tool}
features:
  p: {type: point_to_point, o1: target, o2: tool}
constraints:
  - {output: p.distance, trajectory: 0.1}
  - {output: joint:%s, trajectory: 0.1}
)";
  char text[1024];
  std::snprintf(text, sizeof text, task.c_str(), "j3");
  EXPECT_EQ(taskFromYaml(text).task.constraints[1].output.joint, 1);
  std::snprintf(text, sizeof text, task.c_str(), "j2");
  expectConfigError([&] { (void)taskFromYaml(text); },
                    {"<test>:13: constraints[1].output: joint 'j2' is a mimic of joint 'j1', not a joint coordinate (use joint:j1)"});
  // check lists the couplings.
  std::snprintf(text, sizeof text, task.c_str(), "j1");
  const std::string d = describeTask(taskFromYaml(text));
  EXPECT_NE(d.find("  j4: mimic, q = -1 * j1 - 0.09999999999999998 (not a joint coordinate)\n"), std::string::npos) << d;
}

// --- numbers ------------------------------------------------------------------------------------

TEST(UrdfLimits, ALimitWithoutVelocityOrEffortIsNamed) {
  // urdfdom refuses these files too, without a line: the loader names the element first.
  const auto urdf = [](const std::string& limit) {
    return R"(<robot name="r"><link name="a"/><link name="b"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    )" + limit + R"(
  </joint>
</robot>)";
  };
  expectConfigError([&] { (void)parseUrdf(urdf(R"(<limit lower="0" upper="1" effort="1"/>)"), "<mem>"); },
                    {"<mem>:3: joint 'j' <limit> has no velocity attribute (URDF requires effort and velocity"});
  expectConfigError([&] { (void)parseUrdf(urdf(R"(<limit lower="0" upper="1" velocity="1"/>)"), "<mem>"); },
                    {"<mem>:3: joint 'j' <limit> has no effort attribute"});
  // lower above upper is urdfdom's to accept; only on the chain is it an error.
  const std::string inverted = R"(<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    <limit lower="1" upper="-1" velocity="1" effort="1"/></joint>
  <joint name="k" type="revolute"><parent link="a"/><child link="c"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
</robot>)";
  EXPECT_EQ(parseUrdf(inverted, "<mem>", "a", "c").numJoints(), 1);
  expectConfigError([&] { (void)parseUrdf(inverted, "<mem>", "a", "b"); }, {"<mem>:3: joint 'j' <limit>: lower 1.000000 is above upper"});
}

TEST(UrdfNumbers, AHugeNumberIsOutOfRangeAndATinyOneRoundsToZero) {
  const auto urdf = [](const std::string& z) {
    return R"(<robot name="r"><link name="a"/><link name="b"/>
  <joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin xyz="0 0 )" + z + R"("/></joint>
</robot>)";
  };
  expectConfigError([&] { (void)parseUrdf(urdf("1e400"), "<mem>"); },
                    {"<mem>:2: joint 'j' <origin>: attribute xyz: '1e400' is out of range (a double holds magnitudes up to 1.8e308)"});
  expectConfigError([&] { (void)parseUrdf(urdf("-2e308"), "<mem>"); }, {"'-2e308' is out of range"});
  const Robot r = parseUrdf(urdf("1e-400"), "<mem>");
  EXPECT_EQ(r.chain()[0].X_prev_joint.p.z(), 0.0);
  // urdfdom reads no axis of a fixed joint (real files carry odd ones): neither does the loader.
  const std::string odd_axis = R"(<robot name="r"><link name="a"/><link name="b"/>
  <joint name="j" type="fixed"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/></joint>
</robot>)";
  EXPECT_EQ(parseUrdf(odd_axis, "<mem>").chain().size(), 1);
}

TEST(DescribeRobot, UnboundedIsNoneAndPosesReadBackExactly) {
  const Robot robot = loadUrdf(dataFile("good_continuous_no_limits.urdf"));
  const std::string text = describeRobot(robot);
  EXPECT_EQ(text.find("e+300"), std::string::npos) << text;
  EXPECT_EQ(text.find("00000000000"), std::string::npos) << text;
  EXPECT_NE(text.find("spin      continuous  none                  none                  none\n"), std::string::npos) << text;
  // The pose's 16 numbers read back to the doubles FK gives.
  RobotData d(robot);
  forwardKinematics(robot, Eigen::VectorXd::Zero(robot.numJoints()), d);
  const Eigen::Matrix4d M = linkPose(d, robot.tipIndex()).isometry().matrix();
  std::istringstream in(text.substr(text.find("tip pose")));
  std::string line;
  std::getline(in, line);
  for (int r = 0; r < 4; ++r) {
    std::getline(in, line);
    for (char& ch : line)
      if (ch == '[' || ch == ']') ch = ' ';
    std::istringstream row(line);
    for (int c = 0; c < 4; ++c) {
      double v = 0;
      ASSERT_TRUE(row >> v) << line;
      EXPECT_EQ(v, M(r, c) == 0.0 ? 0.0 : M(r, c)) << "row " << r << " col " << c << ": " << line;
    }
  }
}


// A range of one point ([0, 0] where <limit> gives no lower and upper) loads as URDF says, a
// joint locked there, and is warned about with the file, line and joint, so that it is not a
// silent surprise; kinematics as usual.
TEST(UrdfCorpus, AJointWithAOnePointRangeLoadsWithAWarning) {
  const std::string file = dataFile("good_zero_range.urdf");
  const Robot robot = loadUrdf(file);
  ASSERT_EQ(robot.numJoints(), 3);
  EXPECT_EQ(robot.joints()[1].limits.lower, 0.0);
  EXPECT_EQ(robot.joints()[1].limits.upper, 0.0);
  const auto w = robot.warnings();
  ASSERT_EQ(w.size(), 2u);
  EXPECT_NE(w[0].find(file + ":24: joint 'j2' has lower = upper = 0 (a missing lower or upper reads 0)"), std::string::npos)
      << w[0];
  EXPECT_NE(w[1].find(file + ":31: joint 'j3' has lower = upper = 0.05"), std::string::npos) << w[1];
  expectAgreesWithKdl(robot, 100, 6);
}

}  // namespace
}  // namespace itasc::test
