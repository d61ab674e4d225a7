// frame_to_frame: o2 relative to o1 as f1 = o1 Tx(x) Ty(y) Tz(z), f2 = f1 Rz(yaw) Ry(pitch)
// Rx(roll) (Z-Y-X about moving axes, gimbal lock at pitch = +-pi/2), o2 = f2.
#include "itasc/task/feature_kind.hpp"

namespace itasc {

namespace {
class FrameToFrame final : public FeatureKind {
 public:
  const char* name() const override { return "frame_to_frame"; }
  VirtualKinematicChain read(std::string n, int o1, int o2, const FeatureReader&) const override {
    return makeFrameToFrame(std::move(n), o1, o2);
  }
  std::array<int, 3> angularBlock(const VirtualKinematicChain&) const override { return {3, 4, 5}; }
};
}  // namespace

const FeatureKind& frameToFrameKind() {
  static const FrameToFrame kind;
  return kind;
}

VirtualKinematicChain makeFrameToFrame(std::string name, int o1, int o2) {
  constexpr MotionType T = MotionType::Prismatic, R = MotionType::Revolute;
  VirtualKinematicChain v;
  v.name = std::move(name);
  v.kind = &frameToFrameKind();
  v.o1 = o1;
  v.o2 = o2;
  v.chain.addMotion(Pose::Identity(), T, Eigen::Vector3d::UnitX(), 0);
  v.chain.addMotion(Pose::Identity(), T, Eigen::Vector3d::UnitY(), 1);
  v.chain.addMotion(Pose::Identity(), T, Eigen::Vector3d::UnitZ(), 2);
  v.chain.addMotion(Pose::Identity(), R, Eigen::Vector3d::UnitZ(), 3);
  v.chain.addMotion(Pose::Identity(), R, Eigen::Vector3d::UnitY(), 4);
  v.chain.addMotion(Pose::Identity(), R, Eigen::Vector3d::UnitX(), 5);
  v.coordinate_names = {"x", "y", "z", "yaw", "pitch", "roll"};
  v.submotion = {1, 1, 1, 2, 2, 2};
  return v;
}

}  // namespace itasc
