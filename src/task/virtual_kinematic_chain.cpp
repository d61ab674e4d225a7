#include "itasc/task/virtual_kinematic_chain.hpp"

#include <cmath>
#include <stdexcept>

namespace itasc {

namespace {
const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(), Z = Eigen::Vector3d::UnitZ();
constexpr MotionType T = MotionType::Prismatic, R = MotionType::Revolute;

// Submotion II (f1 -> f2, Euler X-Y-Z) and III (f2 -> o2: back along the beam) of the lasers.
void addLaserSubmotionsIIandIII(PrimitiveChain& c) {
  c.addMotion(Pose::Identity(), R, X, 2);   // phi
  c.addMotion(Pose::Identity(), R, Y, 3);   // theta
  c.addMotion(Pose::Identity(), R, Z, 4);   // psi
  c.addMotion(Pose::Identity(), T, -Z, 5);  // z: o2 = f2 Tz(-z)
}
}  // namespace

const char* toString(FeatureType t) {
  switch (t) {
    case FeatureType::LaserOnPlane: return "laser_on_plane";
    case FeatureType::LaserOnCylinder: return "laser_on_cylinder";
    case FeatureType::FrameToFrame: return "frame_to_frame";
    case FeatureType::Custom: return "custom";
  }
  return "?";
}

int VirtualKinematicChain::coordinateIndex(const std::string& n) const {
  for (int i = 0; i < 6; ++i)
    if (coordinate_names[static_cast<std::size_t>(i)] == n) return i;
  return -1;
}

std::array<int, 3> VirtualKinematicChain::angularBlock() const {
  switch (type) {
    case FeatureType::LaserOnPlane:
    case FeatureType::LaserOnCylinder: return {2, 3, 4};
    case FeatureType::FrameToFrame: return {3, 4, 5};
    case FeatureType::Custom: break;
  }
  std::array<int, 3> rot{-1, -1, -1};
  int n = 0;
  for (int k = 0; k < chain.size(); ++k) {
    if (chain[k].type != MotionType::Revolute) continue;
    if (n == 3) return {-1, -1, -1};
    rot[static_cast<std::size_t>(n++)] = chain[k].coordinate;
  }
  if (n != 3 || rot[0] == rot[1] || rot[0] == rot[2] || rot[1] == rot[2]) return {-1, -1, -1};
  return rot;
}

VirtualKinematicChain makeLaserOnPlane(std::string name, int o1, int o2) {
  VirtualKinematicChain v;
  v.name = std::move(name);
  v.type = FeatureType::LaserOnPlane;
  v.o1 = o1;
  v.o2 = o2;
  v.chain.addMotion(Pose::Identity(), T, X, 0);  // x
  v.chain.addMotion(Pose::Identity(), T, Y, 1);  // y
  addLaserSubmotionsIIandIII(v.chain);
  v.coordinate_names = {"x", "y", "phi", "theta", "psi", "z"};
  v.submotion = {1, 1, 2, 2, 2, 3};
  v.initial << 0, 0, M_PI, 0, 0, 0.5;
  return v;
}

VirtualKinematicChain makeLaserOnCylinder(std::string name, int o1, int o2, double radius) {
  if (!(radius > 0) || !std::isfinite(radius)) throw std::invalid_argument("cylinder radius must be positive");
  VirtualKinematicChain v;
  v.name = std::move(name);
  v.type = FeatureType::LaserOnCylinder;
  v.o1 = o1;
  v.o2 = o2;
  v.radius = radius;
  v.chain.addMotion(Pose::Identity(), T, X, 0);  // x along the axis
  v.chain.addMotion(Pose::Identity(), R, X, 1);  // alpha about the axis
  v.chain.addFixed(Pose::Translation(Eigen::Vector3d(0, 0, radius)));  // onto the surface
  addLaserSubmotionsIIandIII(v.chain);
  v.coordinate_names = {"x", "alpha", "phi", "theta", "psi", "z"};
  v.submotion = {1, 1, 2, 2, 2, 3};
  v.initial << 0, 0, M_PI, 0, 0, 0.5;
  return v;
}

VirtualKinematicChain makeFrameToFrame(std::string name, int o1, int o2) {
  VirtualKinematicChain v;
  v.name = std::move(name);
  v.type = FeatureType::FrameToFrame;
  v.o1 = o1;
  v.o2 = o2;
  v.chain.addMotion(Pose::Identity(), T, X, 0);
  v.chain.addMotion(Pose::Identity(), T, Y, 1);
  v.chain.addMotion(Pose::Identity(), T, Z, 2);
  v.chain.addMotion(Pose::Identity(), R, Z, 3);
  v.chain.addMotion(Pose::Identity(), R, Y, 4);
  v.chain.addMotion(Pose::Identity(), R, X, 5);
  v.coordinate_names = {"x", "y", "z", "yaw", "pitch", "roll"};
  v.submotion = {1, 1, 1, 2, 2, 2};
  return v;
}

}  // namespace itasc
