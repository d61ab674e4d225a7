// Loop closure of every feature type: J_q, J_f, J_u against central finite differences of the
// loop residual, and the consistency step's chi_f(q, chi_u) against M_q, M_u (so also the
// measurement Jacobian H = S J_vkc^-1 J_u of the estimator), at seeded random states.
#include <gtest/gtest.h>

#include <Eigen/SVD>

#include <Eigen/LU>

#include "itasc/kinematics/inverse6.hpp"
#include "itasc/task/loop_closure.hpp"
#include "task_fixtures.hpp"

namespace itasc::test {
namespace {

struct State {
  Eigen::VectorXd q, chiu;
};

// The loop residual e = poseError(VKC side, robot side) as a function of (q, chi_f, chi_u).
Vector6 residual(const Task& task, int f, const Eigen::VectorXd& q, const Vector6& chif, const Eigen::VectorXd& chiu) {
  RobotData rd(task.robot);
  forwardKinematics(task.robot, q, rd);
  LoopData d(task, f);
  d.chif = chif;
  loopPoses(task, f, rd, chiu, d);
  return poseError(d.X_W_O2_vkc, d.X_W_O2);
}

class LoopClosure : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    tf_ = taskFromYaml(allFeaturesYaml());
    f_ = tf_.task.featureIndex(GetParam());
    ASSERT_GE(f_, 0);
  }
  // A random state near the scene's start, with chi_f consistent. States where the loop has
  // no solution (a laser beam passing beside the barrel) are drawn again.
  bool randomConsistentState(std::mt19937& rng, State& s, LoopData& d, RobotData& rd) {
    for (int attempt = 0; attempt < 20; ++attempt)
      if (tryRandomConsistentState(rng, s, d, rd)) return true;
    return false;
  }
  bool tryRandomConsistentState(std::mt19937& rng, State& s, LoopData& d, RobotData& rd) {
    const Task& t = tf_.task;
    drawNearStart(t, rng, s.q, s.chiu);
    forwardKinematics(t.robot, s.q, rd);
    Task generous = t;
    generous.consistency.max_iterations = 100;
    d.chif = t.features[static_cast<std::size_t>(f_)].initial;
    const LoopStatus st = makeConsistent(generous, f_, rd, s.chiu, d);
    return st == LoopStatus::Converged || st == LoopStatus::NearSingular;
  }
  TaskFile tf_;
  int f_ = -1;
};

TEST_P(LoopClosure, ConsistencyClosesTheLoopBelow1e10) {
  const Task& t = tf_.task;
  std::mt19937 rng(1);
  RobotData rd(t.robot);
  LoopData d(t, f_);
  State s;
  for (int trial = 0; trial < 200; ++trial) {
    ASSERT_TRUE(randomConsistentState(rng, s, d, rd)) << "trial " << trial;
    EXPECT_LT(residual(t, f_, s.q, d.chif, s.chiu).cwiseAbs().maxCoeff(), 1e-10);
    // Warm start from a perturbed chi_f converges within the cycle's iteration cap.
    const Vector6 exact = d.chif;
    d.chif += 1e-3 * Vector6::Ones();
    ASSERT_EQ(makeConsistent(t, f_, rd, s.chiu, d), LoopStatus::Converged);
    EXPECT_LE(d.iterations, t.consistency.max_iterations);
    EXPECT_TRUE(matrixNear(d.chif, exact, 1e-9));
  }
}

TEST_P(LoopClosure, JacobiansEqualFiniteDifferencesOfTheResidual) {
  const Task& t = tf_.task;
  std::mt19937 rng(2);
  RobotData rd(t.robot);
  LoopData d(t, f_);
  State s;
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    ASSERT_TRUE(randomConsistentState(rng, s, d, rd));
    ASSERT_NE(loopJacobians(t, f_, rd, d), LoopStatus::Singular);
    Matrix6X Jq(6, t.numJoints()), Ju(6, t.numUncertain());
    Matrix6 Jf;
    for (int i = 0; i < t.numJoints(); ++i) {
      Eigen::VectorXd qp = s.q, qm = s.q;
      qp[i] += h;
      qm[i] -= h;
      Jq.col(i) = (residual(t, f_, qp, d.chif, s.chiu) - residual(t, f_, qm, d.chif, s.chiu)) / (2 * h);
    }
    for (int i = 0; i < 6; ++i) {
      Vector6 cp = d.chif, cm = d.chif;
      cp[i] += h;
      cm[i] -= h;
      Jf.col(i) = (residual(t, f_, s.q, cp, s.chiu) - residual(t, f_, s.q, cm, s.chiu)) / (2 * h);
    }
    for (int i = 0; i < t.numUncertain(); ++i) {
      Eigen::VectorXd up = s.chiu, um = s.chiu;
      up[i] += h;
      um[i] -= h;
      Ju.col(i) = (residual(t, f_, s.q, d.chif, up) - residual(t, f_, s.q, d.chif, um)) / (2 * h);
    }
    EXPECT_TRUE(matrixNear(d.Jq, Jq, 1e-6)) << "J_q, trial " << trial;
    EXPECT_TRUE(matrixNear(Matrix6(-d.J_vkc), Jf, 1e-6)) << "J_f = -J_vkc, trial " << trial;
    EXPECT_TRUE(matrixNear(d.Ju, Ju, 1e-6)) << "J_u, trial " << trial;
  }
}

// chi_f(q, chi_u) through the consistency step: d chi_f / dq = M_q, d chi_f / d chi_u = M_u.
// For a laser, row z of M_u is the estimator's H (eq. 28 with H = -S J_f^-1 J_u).
TEST_P(LoopClosure, ConsistentFeatureCoordinatesMoveAsMqAndMuSay) {
  const Task& t = tf_.task;
  std::mt19937 rng(3);
  RobotData rd(t.robot);
  LoopData d(t, f_), dp(t, f_), dm(t, f_);
  State s;
  const double h = 1e-6;
  for (int trial = 0; trial < 30; ++trial) {
    ASSERT_TRUE(randomConsistentState(rng, s, d, rd));
    ASSERT_NE(loopJacobians(t, f_, rd, d), LoopStatus::Singular);
    Matrix6X Mq(6, t.numJoints()), Mu(6, t.numUncertain());
    auto solve = [&](const Eigen::VectorXd& q, const Eigen::VectorXd& chiu, LoopData& out) {
      RobotData r(t.robot);
      forwardKinematics(t.robot, q, r);
      out.chif = d.chif;
      EXPECT_EQ(makeConsistent(t, f_, r, chiu, out), LoopStatus::Converged);
      return out.chif;
    };
    for (int i = 0; i < t.numJoints(); ++i) {
      Eigen::VectorXd qp = s.q, qm = s.q;
      qp[i] += h;
      qm[i] -= h;
      Mq.col(i) = (solve(qp, s.chiu, dp) - solve(qm, s.chiu, dm)) / (2 * h);
    }
    for (int i = 0; i < t.numUncertain(); ++i) {
      Eigen::VectorXd up = s.chiu, um = s.chiu;
      up[i] += h;
      um[i] -= h;
      Mu.col(i) = (solve(s.q, up, dp) - solve(s.q, um, dm)) / (2 * h);
    }
    EXPECT_TRUE(matrixNear(d.Mq, Mq, 1e-6)) << "M_q, trial " << trial;
    EXPECT_TRUE(matrixNear(d.Mu, Mu, 1e-6)) << "M_u (H), trial " << trial;
  }
}

// J_vkc^-1 by 3 x 3 blocks (Schur complement of the Euler angles' angular block) and by
// Gauss-Jordan, against Eigen's fully pivoted LU, at random consistent states; and the inverse
// the loop keeps (loopJacobians) is the block one for every shipped feature type.
TEST_P(LoopClosure, VkcJacobianInversesEqualAFullyPivotedLu) {
  const Task& t = tf_.task;
  const VirtualKinematicChain& v = t.features[static_cast<std::size_t>(f_)];
  ASSERT_GE(v.angularBlock()[0], 0) << "every feature of the battery has an angular block";
  std::mt19937 rng(5);
  RobotData rd(t.robot);
  LoopData d(t, f_);
  State s;
  double worst_blocks = 0, worst_gj = 0, worst_loop = 0;
  for (int trial = 0; trial < 200; ++trial) {
    ASSERT_TRUE(randomConsistentState(rng, s, d, rd)) << "trial " << trial;
    ASSERT_FALSE(isFailure(loopJacobians(t, f_, rd, d)));
    const Eigen::FullPivLU<Matrix6> lu(d.J_vkc);
    ASSERT_TRUE(lu.isInvertible());
    const Matrix6 ref = lu.inverse();
    // Each inverse is accurate to about eps cond(J) relative to |J^-1|.
    const double cond = d.J_vkc.cwiseAbs().colwise().sum().maxCoeff() * ref.cwiseAbs().colwise().sum().maxCoeff();
    const double tol = 1e-14 * cond * ref.cwiseAbs().maxCoeff();
    Matrix6 blocks, gj;
    ASSERT_TRUE(invert6ByAngularBlock(d.J_vkc, v.angularBlock(), blocks));
    ASSERT_TRUE(invert6(d.J_vkc, gj));
    worst_blocks = std::max(worst_blocks, (blocks - ref).cwiseAbs().maxCoeff() / tol);
    worst_gj = std::max(worst_gj, (gj - ref).cwiseAbs().maxCoeff() / tol);
    worst_loop = std::max(worst_loop, (d.Jinv - ref).cwiseAbs().maxCoeff() / tol);
    // A laser loop inverts in closed form (laserJacobians), every other by blocks.
    if (!d.closed_form) {
      EXPECT_TRUE(matrixNear(d.Jinv, blocks, 0.0)) << "the loop inverts by blocks, trial " << trial;
    }
  }
  EXPECT_LT(worst_blocks, 1.0);
  EXPECT_LT(worst_gj, 1.0);
  EXPECT_LT(worst_loop, 1.0);
  std::printf("[ inverse  ] %s: worst error / (1e-14 cond |J^-1|): blocks %.3g, Gauss-Jordan %.3g, the loop's (%s) %.3g\n",
              GetParam().c_str(), worst_blocks, worst_gj, d.closed_form ? "closed form" : "blocks", worst_loop);
}

INSTANTIATE_TEST_SUITE_P(EveryFeatureType, LoopClosure, ::testing::Values("a", "b", "p", "c", "d"),
                         [](const auto& info) { return info.param; });

TEST(LoopClosureStatus, GrazingBeamIsASingularFeature) {
  // A laser whose beam is parallel to the plane: theta = pi/2 is the gimbal lock of the
  // X-Y-Z sequence and the grazing incidence; J_vkc loses rank.
  TaskFile tf = taskFromYaml(allFeaturesYaml());
  const Task& t = tf.task;
  const int f = t.featureIndex("a");
  LoopData d(t, f);
  RobotData rd(t.robot);
  forwardKinematics(t.robot, t.q0, rd);
  d.chif << 0.6, 0.0, M_PI, M_PI / 2, 0.0, 0.3;
  loopPoses(t, f, rd, t.uncertaintyValues(), d);
  vkcJacobian(t, f, d);
  Eigen::JacobiSVD<Matrix6> svd(d.J_vkc);
  EXPECT_LT(svd.singularValues()[5] / svd.singularValues()[0], 1e-12);
  EXPECT_EQ(loopJacobians(t, f, rd, d), LoopStatus::Singular);
}

TEST(LoopClosureStatus, BeamMissingTheBarrelHasNoSolution) {
  TaskFile tf = taskFromYaml(allFeaturesYaml());
  const Task& t = tf.task;
  const int f = t.featureIndex("b");
  LoopData d(t, f);
  RobotData rd(t.robot);
  Eigen::VectorXd q = t.q0;
  q[0] += 0.8;  // turn the robot: laser b now points far beside the barrel
  forwardKinematics(t.robot, q, rd);
  const Vector6 before = d.chif;
  EXPECT_EQ(makeConsistent(t, f, rd, t.uncertaintyValues(), d), LoopStatus::NoSolution);
  EXPECT_TRUE(matrixNear(d.chif, before, 0.0));
  EXPECT_TRUE(isFailure(LoopStatus::NoSolution));
}

TEST(LoopClosureStatus, LaserLoopsMustMeetTheFrontFaceInFrontOfTheLaser) {
  const VirtualKinematicChain v = makeLaserOnCylinder("b", 0, 1, 0.285);
  Vector6 c;
  c << 0.5, 0.1, M_PI, 0.0, 0.0, 0.4;  // beam against the outward normal, spot ahead
  EXPECT_TRUE(seesFrontFace(v, c));
  c[2] = 0.0;  // beam along the outward normal: the far side of the barrel, seen from inside
  EXPECT_FALSE(seesFrontFace(v, c));
  c << 0.5, 0.1, M_PI, 0.0, 0.0, -0.4;  // spot behind the laser
  EXPECT_FALSE(seesFrontFace(v, c));
  c << 0.5, 0.1, M_PI - 1.0, 0.4, 0.0, 0.4;  // oblique but still entering the surface
  EXPECT_TRUE(seesFrontFace(v, c));
  EXPECT_TRUE(seesFrontFace(makeFrameToFrame("p", 0, 1), Vector6::Zero()));  // no such rule
}

// The block inverse on random matrices, and its refusals: an angular block or a Schur
// complement near singular (J itself fine) is left to Gauss-Jordan; bad column sets too.
TEST(Inverse6, BlocksEqualLuAndRefuseIllConditionedBlocks) {
  std::mt19937 rng(9);
  std::normal_distribution<double> g(0, 1);
  const std::array<int, 3> rot = {2, 3, 4};
  for (int trial = 0; trial < 300; ++trial) {
    Matrix6 J;
    for (int i = 0; i < 36; ++i) J.data()[i] = g(rng);
    const Matrix6 ref = J.fullPivLu().inverse();
    Matrix6 inv;
    const double cond = J.cwiseAbs().colwise().sum().maxCoeff() * ref.cwiseAbs().colwise().sum().maxCoeff();
    if (invert6ByAngularBlock(J, rot, inv, 1e-3)) {
      // Without pivoting the error grows with the blocks' conditioning too: bounded at 1e-3.
      EXPECT_LT((inv - ref).cwiseAbs().maxCoeff(), 1e-10 * cond * ref.cwiseAbs().maxCoeff()) << "trial " << trial;
    }
    // The angular block of the rot columns made singular (rank 2), J still invertible.
    Matrix6 K = J;
    K.block<3, 1>(3, 4) = K.block<3, 1>(3, 2) + K.block<3, 1>(3, 3);
    ASSERT_TRUE(K.fullPivLu().isInvertible());
    EXPECT_FALSE(invert6ByAngularBlock(K, rot, inv));
    Matrix6 gj;
    EXPECT_TRUE(invert6(K, gj));
    EXPECT_LT((gj * K - Matrix6::Identity()).cwiseAbs().maxCoeff(), 1e-8);
  }
  Matrix6 inv;
  EXPECT_FALSE(invert6ByAngularBlock(Matrix6::Identity(), {2, 2, 4}, inv));
  EXPECT_FALSE(invert6ByAngularBlock(Matrix6::Identity(), {-1, -1, -1}, inv));
  EXPECT_FALSE(invert6ByAngularBlock(Matrix6::Identity(), {0, 1, 6}, inv));
  EXPECT_FALSE(invert6(Matrix6::Zero(), inv));
}

TEST(LoopClosureStatus, NonFiniteInputKeepsThePreviousChif) {
  TaskFile tf = taskFromYaml(allFeaturesYaml());
  const Task& t = tf.task;
  LoopData d(t, 0);
  RobotData rd(t.robot);
  forwardKinematics(t.robot, t.q0, rd);
  Eigen::VectorXd chiu = t.uncertaintyValues();
  chiu[0] = std::numeric_limits<double>::quiet_NaN();
  const Vector6 before = d.chif;
  EXPECT_EQ(makeConsistent(t, 0, rd, chiu, d), LoopStatus::NonFinite);
  EXPECT_TRUE(matrixNear(d.chif, before, 0.0));
}

}  // namespace
}  // namespace itasc::test
