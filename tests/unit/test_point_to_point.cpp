// The worked example of a new feature kind (src/task/features/point_to_point.cpp, one file plus
// one registration line): read from a task file, closed by Gauss-Newton, its distance equal to
// the distance between the two origins computed independently from the robot's kinematics, and
// a distance constraint tracked in closed loop by the unchanged Controller. (Its Jacobians are
// in the all-kinds battery of test_loop_closure.cpp, feature "d", against finite differences.)
#include <gtest/gtest.h>

#include "itasc/runtime/controller.hpp"
#include "itasc/task/feature_kind.hpp"
#include "task_fixtures.hpp"

namespace itasc::test {
namespace {

const char* kTask = R"(
robot:
  urdf: ../models/puma560.urdf
  q0: [0.252766, 0.881173, -3.18863, 0.0, -0.834136, 3.394359]
objects:
  target: {frame: [{xyz: [0.3, 0.4, 0.1]}]}
  tool: {parent: flange, frame: [{xyz: [0.0, 0.0, 0.1]}]}
features:
  d: {type: point_to_point, o1: target, o2: tool, initial: {distance: 0.5}}
constraints:
  - {output: d.distance, gain: 5, trajectory: {type: sine, amplitude: 0.05, period: 4, offset: 0.45}}
simulation: {dt: 0.001, duration: 1}
)";

// |p_tool - p_target| from the robot's forward kinematics and the objects' constant offsets.
double trueDistance(const Task& t, const Eigen::VectorXd& q) {
  RobotData rd(t.robot);
  forwardKinematics(t.robot, q, rd);
  const Eigen::Vector3d tool = linkPose(rd, t.objects[static_cast<std::size_t>(t.objectIndex("tool"))].link) *
                               Eigen::Vector3d(0.0, 0.0, 0.1);
  return (tool - Eigen::Vector3d(0.3, 0.4, 0.1)).norm();
}

TEST(PointToPoint, IsReadFromATaskFileAndTracksItsDistanceInClosedLoop) {
  const TaskFile tf = taskFromYaml(kTask);
  const Task& t = tf.task;
  ASSERT_EQ(t.features[0].kind, &pointToPointKind());
  EXPECT_STREQ(t.features[0].typeName(), "point_to_point");
  Controller c(t);
  const int n = t.numJoints(), dist = t.features[0].coordinateIndex("distance");
  Eigen::VectorXd q = t.q0, qdot(n);
  double worst_model = 0, worst_tracking_late = 0;
  const double dt = 1e-3;
  for (int k = 0; k <= 4000; ++k) {
    const double time = k * dt;
    const CycleStatus st = c.step(time, q, qdot);
    ASSERT_NE(st.health, CycleHealth::Failed) << "t = " << time;
    // chi_f's distance is the true distance of the two origins at this q.
    worst_model = std::max(worst_model, std::abs(c.chif(0)[dist] - trueDistance(t, q)));
    if (time > 2.0) worst_tracking_late = std::max(worst_tracking_late, std::abs(c.yd()[0] - trueDistance(t, q)));
    q += dt * qdot;
  }
  EXPECT_LT(worst_model, 1e-10);
  // A first-order loop with gain 5 tracking a sine of 0.05 m at 4 s with feed-forward: the
  // remaining error is the explicit Euler step's, far below a millimetre.
  EXPECT_LT(worst_tracking_late, 1e-4);
  std::printf("point_to_point: |chi_f distance - true distance| <= %.2g m, tracking error after 2 s <= %.2g m\n",
              worst_model, worst_tracking_late);
}

TEST(PointToPoint, IsListedAndUnknownTypesNameIt) {
  EXPECT_NE(featureKindNames().find("point_to_point"), std::string::npos);
  EXPECT_EQ(findFeatureKind("point_to_point"), &pointToPointKind());
  EXPECT_EQ(findFeatureKind("laser_on_sphere"), nullptr);
}

}  // namespace
}  // namespace itasc::test
