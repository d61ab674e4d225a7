// The C++ reference of tests/python/test_kinematics.py: the library's forwardKinematics and
// frameJacobian called directly, without the binding.
//   itasc_kinematics_reference URDF BASE TIP < q rows (n numbers each)
// prints per row: the 16 entries of X_W_tip (row-major), then the 6 x n Jacobian (row-major),
// each as %.17g (round-trip exact).
#include <cstdio>
#include <iostream>

#include "itasc/kinematics/robot.hpp"
#include "itasc/kinematics/urdf_loader.hpp"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s URDF BASE TIP < q rows\n", argv[0]);
    return 1;
  }
  const itasc::Robot robot = itasc::loadUrdf(argv[1], argv[2], argv[3]);
  itasc::RobotData data(robot);
  const int n = robot.numJoints();
  Eigen::VectorXd q(n);
  itasc::Matrix6X J(6, n);
  for (;;) {
    for (int i = 0; i < n; ++i)
      if (!(std::cin >> q[i])) return 0;
    itasc::forwardKinematics(robot, q, data);
    const itasc::Pose X = itasc::linkPose(data, robot.tipIndex());
    itasc::frameJacobian(robot, data, robot.tipIndex(), X.p, J);
    for (int r = 0; r < 3; ++r) std::printf("%.17g %.17g %.17g %.17g ", X.R(r, 0), X.R(r, 1), X.R(r, 2), X.p[r]);
    std::printf("0 0 0 1");
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < n; ++c) std::printf(" %.17g", J(r, c));
    std::printf("\n");
  }
}
