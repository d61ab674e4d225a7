#include "itasc/kinematics/robot.hpp"

#include <stdexcept>

#include "itasc/number_text.hpp"

namespace itasc {

Robot::Robot(std::string name, std::string base_link, PrimitiveChain chain,
             std::vector<std::string> segment_joint, std::vector<std::string> segment_child_link,
             std::vector<RobotJoint> joints, std::vector<JointCoupling> couplings)
    : name_(std::move(name)),
      base_link_(std::move(base_link)),
      chain_(std::move(chain)),
      segment_joint_(std::move(segment_joint)),
      segment_child_link_(std::move(segment_child_link)),
      joints_(std::move(joints)),
      couplings_(std::move(couplings)) {
  if (static_cast<int>(segment_child_link_.size()) != chain_.size() ||
      static_cast<int>(segment_joint_.size()) != chain_.size())
    throw std::invalid_argument("Robot: one link and one joint name per chain segment expected");
  if (chain_.numCoordinates() != static_cast<int>(joints_.size()))
    throw std::invalid_argument("Robot: number of joint coordinates does not match the chain");
  for (const JointCoupling& c : couplings_)
    if (c.master < 0 || c.master >= numJoints()) throw std::invalid_argument("Robot: a coupling's master is not a joint");
}

std::vector<std::string> Robot::warnings() const {
  std::vector<std::string> w;
  for (const RobotJoint& j : joints_)
    if (!hasVelocityLimit(j.limits))
      w.push_back((j.source.empty() ? "" : j.source + ": ") + "joint '" + j.name +
                  "' has no velocity limit (no <limit velocity> > 0): its speed is not limited; set robot.velocity_limits");
  // A range of one point locks the joint there (the solver's bounds keep it): URDF reads a
  // missing lower or upper as 0, so a <limit> with only effort and velocity reads [0, 0].
  for (const RobotJoint& j : joints_)
    if (j.limits.bounded && j.limits.lower == j.limits.upper) {
      w.push_back((j.source.empty() ? "" : j.source + ": ") + "joint '" + j.name + "' has lower = upper = " +
                  shortestNumber(j.limits.lower) +
                  " (a missing lower or upper reads 0): it cannot move, and the solver holds it there; give its range "
                  "in <limit lower upper>, or make it fixed");
    }
  return w;
}

int Robot::linkIndex(const std::string& link) const {
  if (link == base_link_) return -1;
  for (std::size_t k = 0; k < segment_child_link_.size(); ++k)
    if (segment_child_link_[k] == link) return static_cast<int>(k);
  std::string list = base_link_;
  for (const auto& l : segment_child_link_) list += ", " + l;
  throw std::invalid_argument("link '" + link + "' is not on the robot's chain (links: " + list + ")");
}

std::vector<std::string> Robot::linkNames() const {
  std::vector<std::string> names{base_link_};
  names.insert(names.end(), segment_child_link_.begin(), segment_child_link_.end());
  return names;
}

int Robot::jointIndex(const std::string& joint) const {
  for (std::size_t i = 0; i < joints_.size(); ++i)
    if (joints_[i].name == joint) return static_cast<int>(i);
  return -1;
}

void forwardKinematics(const Robot& robot, const Eigen::VectorXd& q, RobotData& data) {
  forwardKinematics(robot.chain(), q.data(), Pose::Identity(), data.links);
}

void frameJacobian(const Robot& robot, const RobotData& data, int link, const Eigen::Vector3d& p_W,
                   Eigen::Ref<Matrix6X> J) {
  J.setZero();
  if (link >= 0) addJacobian(robot.chain(), data.links, link, p_W, 1.0, J);
}

}  // namespace itasc
