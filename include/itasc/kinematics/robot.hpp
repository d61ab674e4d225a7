#pragma once
// The robot model (immutable, built once from URDF) and its workspace RobotData.
//
// The world frame w is the robot's base link (as in the paper, section III-A). The model is
// the serial chain of URDF joints from the chosen base link to the chosen tip link; every
// revolute, continuous or prismatic joint on it is one joint coordinate q_i, in the order
// from base to tip. Fixed joints are constant segments. The number of joints is a run-time
// property of the model.
//
// Mimic joints (URDF <mimic joint="m" multiplier="a" offset="b">) on the chain are not joint
// coordinates: the joint follows its master m, q_mimic = a * q_m + b, in forward kinematics,
// and its Jacobian column is added, times a, into the master's (couplings()). The mimic's
// position and velocity limits are folded into the master's (urdf_loader.hpp).

#include <string>
#include <vector>

#include "itasc/kinematics/primitive_chain.hpp"

namespace itasc {

struct JointLimits {
  double lower = -1e300;   ///< rad or m
  double upper = 1e300;    ///< rad or m
  double velocity = 1e300; ///< rad/s or m/s, > 0
  bool bounded = false;    ///< false for continuous joints
};

/// The largest velocity limit that means "no limit" (JointLimits::velocity's default).
inline constexpr double kNoVelocityLimit = 1e300;
inline bool hasVelocityLimit(const JointLimits& l) { return l.velocity < kNoVelocityLimit; }

struct RobotJoint {
  std::string name;
  MotionType type = MotionType::Revolute;  ///< Revolute (also URDF continuous) or Prismatic
  JointLimits limits;
  std::string source;  ///< where the joint is defined ("<file>:<line>"), for messages; may be empty
};

/// A joint of the chain that mimics a joint coordinate: q_joint = multiplier * q[master] + offset.
struct JointCoupling {
  std::string joint;  ///< the mimic joint's name
  int master = -1;    ///< index of the master in q
  double multiplier = 1.0;
  double offset = 0.0;
};

/// Link index convention: -1 is the base link (pose: identity in w); k >= 0 is the link after
/// chain segment k (the child link of the k-th URDF joint on the path from base to tip).
class Robot {
 public:
  Robot() = default;
  Robot(std::string name, std::string base_link, PrimitiveChain chain,
        std::vector<std::string> segment_joint, std::vector<std::string> segment_child_link,
        std::vector<RobotJoint> joints, std::vector<JointCoupling> couplings = {});

  const std::string& name() const { return name_; }
  int numJoints() const { return static_cast<int>(joints_.size()); }
  const std::vector<RobotJoint>& joints() const { return joints_; }
  const PrimitiveChain& chain() const { return chain_; }
  const std::string& baseLink() const { return base_link_; }
  const std::string& tipLink() const { return segment_child_link_.empty() ? base_link_ : segment_child_link_.back(); }
  int tipIndex() const { return chain_.size() - 1; }
  /// The mimic joints of the chain, base to tip (empty for most robots).
  const std::vector<JointCoupling>& couplings() const { return couplings_; }
  /// Sets joint i's velocity limit (> 0, kNoVelocityLimit for none), e.g. from the task file's
  /// robot.velocity_limits. Configuration time only.
  void setVelocityLimit(int i, double velocity) { joints_[static_cast<std::size_t>(i)].limits.velocity = velocity; }
  /// What the model lacks that a user should know (one line each, naming the file and line):
  /// joints of the chain without a velocity limit.
  std::vector<std::string> warnings() const;

  /// Index of a link on the chain (-1 for the base); throws std::invalid_argument naming the
  /// link and the links on the chain if it is not one of them.
  int linkIndex(const std::string& link) const;
  /// Every link on the chain, base first.
  std::vector<std::string> linkNames() const;
  /// Index of a joint coordinate by joint name; -1 if absent.
  int jointIndex(const std::string& joint) const;
  /// Child link of segment k and the URDF joint name of segment k.
  const std::string& segmentLink(int k) const { return segment_child_link_[static_cast<std::size_t>(k)]; }
  const std::string& segmentJoint(int k) const { return segment_joint_[static_cast<std::size_t>(k)]; }

 private:
  std::string name_;
  std::string base_link_;
  PrimitiveChain chain_;
  std::vector<std::string> segment_joint_;
  std::vector<std::string> segment_child_link_;
  std::vector<RobotJoint> joints_;
  std::vector<JointCoupling> couplings_;
};

/// Workspace: poses of every link. Built once per model; reused each cycle.
struct RobotData {
  ChainData links;
  explicit RobotData(const Robot& robot) : links(robot.chain()) {}
};

/// Forward kinematics of all links (q.size() == numJoints()). No allocation.
void forwardKinematics(const Robot& robot, const Eigen::VectorXd& q, RobotData& data);

/// X_W_L: pose of link `link` (see the index convention). Precondition: forwardKinematics.
inline Pose linkPose(const RobotData& data, int link) {
  return link < 0 ? Pose::Identity() : data.links.X_W_frame[static_cast<std::size_t>(link)];
}

/// Geometric Jacobian (6 x numJoints) of the frame rigidly attached to link `link` whose origin
/// is p_W: expressed in w, reference point p_W, twist [v; w] (KDL's convention for the tip;
/// Pinocchio's LOCAL_WORLD_ALIGNED). Overwrites J. Precondition: forwardKinematics.
/// No allocation.
void frameJacobian(const Robot& robot, const RobotData& data, int link, const Eigen::Vector3d& p_W,
                   Eigen::Ref<Matrix6X> J);

}  // namespace itasc
