// point_to_point: the worked example of a new feature kind (docs/design.md, "A new feature
// type"): the distance between the origins of o1 and o2 as a feature coordinate.
//   f1 = o1 Rz(yaw) Ry(pitch)   submotion I: the direction from o1 to o2 (x of f1), Z-Y about
//                               moving axes: (cos pitch cos yaw, cos pitch sin yaw, -sin pitch)
//   f2 = f1 Tx(distance)        submotion II: o2's origin, `distance` along that direction
//   o2 = f2 Rz(a) Ry(b) Rx(c)   submotion III: o2's orientation (Z-Y-X about moving axes)
// Singular where the distance is 0 (no direction), pitch = +-pi/2 (o2 straight above or below
// o1: yaw undefined) or b = +-pi/2 (gimbal lock of the orientation); Gauss-Newton reports it.
// No closed form, no sensor: every other default of FeatureKind holds. This file and one line in
// src/task/feature_kinds.cpp are the whole of it.
#include "itasc/task/feature_kind.hpp"

namespace itasc {

namespace {
class PointToPoint final : public FeatureKind {
 public:
  const char* name() const override { return "point_to_point"; }
  VirtualKinematicChain read(std::string n, int o1, int o2, const FeatureReader&) const override {
    return makePointToPoint(std::move(n), o1, o2);
  }
  // J_vkc by 3 x 3 blocks: the orientation's Z-Y-X angles a, b, c carry an invertible angular
  // block (away from b = +-pi/2); the Schur complement is that of yaw, pitch and distance.
  std::array<int, 3> angularBlock(const VirtualKinematicChain&) const override { return {3, 4, 5}; }
};
}  // namespace

const FeatureKind& pointToPointKind() {
  static const PointToPoint kind;
  return kind;
}

VirtualKinematicChain makePointToPoint(std::string name, int o1, int o2) {
  constexpr MotionType T = MotionType::Prismatic, R = MotionType::Revolute;
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(), Z = Eigen::Vector3d::UnitZ();
  VirtualKinematicChain v;
  v.name = std::move(name);
  v.kind = &pointToPointKind();
  v.o1 = o1;
  v.o2 = o2;
  v.chain.addMotion(Pose::Identity(), R, Z, 0);  // yaw
  v.chain.addMotion(Pose::Identity(), R, Y, 1);  // pitch
  v.chain.addMotion(Pose::Identity(), T, X, 2);  // distance
  v.chain.addMotion(Pose::Identity(), R, Z, 3);  // a
  v.chain.addMotion(Pose::Identity(), R, Y, 4);  // b
  v.chain.addMotion(Pose::Identity(), R, X, 5);  // c
  v.coordinate_names = {"yaw", "pitch", "distance", "a", "b", "c"};
  v.submotion = {1, 1, 2, 3, 3, 3};
  v.initial << 0, 0, 0.5, 0, 0, 0;
  return v;
}

}  // namespace itasc
