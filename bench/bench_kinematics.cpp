// FK + Jacobian of the 6-DOF arm at the tool flange: itasc against KDL, same configurations.
// FkJacMimic: the same on tests/data/good_mimic.urdf (6 moving joints, 3 of them mimics: 3 joint
// coordinates), the coupled path of primitive_chain.cpp; KDL on its 6 joints with q expanded and
// the columns summed by hand.
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include "bench_util.hpp"
#include "itasc/kinematics/urdf_loader.hpp"
#include "kdl_bridge.hpp"

namespace itasc::bench {
namespace {

constexpr int kConfigs = 64;

const Robot& puma() {
  static const Robot robot = loadUrdf(std::string(ITASC_SOURCE_DIR) + "/models/puma560.urdf", "base_link", "flange");
  return robot;
}

void BM_itasc_FkJac(benchmark::State& state) {
  const Robot& robot = puma();
  RobotData data(robot);
  Matrix6X J(6, robot.numJoints());
  const auto qs = seededConfigurations(robot.numJoints(), kConfigs);
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    const Eigen::VectorXd& q = qs[i++ % kConfigs];
    forwardKinematics(robot, q, data);
    const Pose& X = data.links.X_W_frame.back();
    frameJacobian(robot, data, robot.tipIndex(), X.p, J);
    sum += X.p.x() + J(0, 1);
    benchmark::ClobberMemory();
  }
  sink("BM_itasc_FkJac", sum);
}
BENCHMARK(BM_itasc_FkJac);

void BM_kdl_FkJac(benchmark::State& state) {
  const KDL::Chain chain = test::toKdlChain(puma().chain());
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac(chain);
  KDL::JntArray q(chain.getNrOfJoints());
  KDL::Jacobian J(chain.getNrOfJoints());
  KDL::Frame F;
  const auto qs = seededConfigurations(static_cast<int>(chain.getNrOfJoints()), kConfigs);
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    const Eigen::VectorXd& qe = qs[i++ % kConfigs];
    for (unsigned j = 0; j < chain.getNrOfJoints(); ++j) q(j) = qe[j];
    fk.JntToCart(q, F);
    jac.JntToJac(q, J);
    sum += F.p.x() + J(0, 1);
    benchmark::ClobberMemory();
  }
  sink("BM_kdl_FkJac", sum);
}
BENCHMARK(BM_kdl_FkJac);

const Robot& mimicRobot() {
  static const Robot robot = loadUrdf(std::string(ITASC_SOURCE_DIR) + "/tests/data/good_mimic.urdf", "base", "tool");
  return robot;
}

void BM_itasc_FkJacMimic(benchmark::State& state) {
  const Robot& robot = mimicRobot();
  RobotData data(robot);
  Matrix6X J(6, robot.numJoints());
  const auto qs = seededConfigurations(robot.numJoints(), kConfigs);
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    const Eigen::VectorXd& q = qs[i++ % kConfigs];
    forwardKinematics(robot, q, data);
    const Pose& X = data.links.X_W_frame.back();
    frameJacobian(robot, data, robot.tipIndex(), X.p, J);
    sum += X.p.x() + J(0, 1);
    benchmark::ClobberMemory();
  }
  sink("BM_itasc_FkJacMimic", sum);
}
BENCHMARK(BM_itasc_FkJacMimic);

void BM_kdl_FkJacMimic(benchmark::State& state) {
  const PrimitiveChain& pc = mimicRobot().chain();
  const KDL::Chain chain = test::toKdlChain(pc);
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac(chain);
  KDL::JntArray q(chain.getNrOfJoints());
  KDL::Jacobian Jk(chain.getNrOfJoints());
  Matrix6X J(6, mimicRobot().numJoints());
  KDL::Frame F;
  const auto qs = seededConfigurations(mimicRobot().numJoints(), kConfigs);
  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    const Eigen::VectorXd& qe = qs[i++ % kConfigs];
    unsigned j = 0;
    for (int k = 0; k < pc.size(); ++k)
      if (pc[k].type != MotionType::Fixed) q(j++) = pc[k].multiplier * qe[pc[k].coordinate] + pc[k].offset;
    fk.JntToCart(q, F);
    jac.JntToJac(q, Jk);
    J.setZero();
    j = 0;
    for (int k = 0; k < pc.size(); ++k)
      if (pc[k].type != MotionType::Fixed) {
        for (int r = 0; r < 6; ++r) J(r, pc[k].coordinate) += pc[k].multiplier * Jk(static_cast<unsigned>(r), j);
        ++j;
      }
    sum += F.p.x() + J(0, 1);
    benchmark::ClobberMemory();
  }
  sink("BM_kdl_FkJacMimic", sum);
}
BENCHMARK(BM_kdl_FkJacMimic);

}  // namespace
}  // namespace itasc::bench
