#include "itasc/task/task.hpp"

#include <cmath>

#include "itasc/error.hpp"

namespace itasc {

int Task::uncertaintyIndex(const std::string& n) const {
  for (std::size_t i = 0; i < uncertainty.size(); ++i)
    if (uncertainty[i].name == n) return static_cast<int>(i);
  return -1;
}
int Task::objectIndex(const std::string& n) const {
  for (std::size_t i = 0; i < objects.size(); ++i)
    if (objects[i].name == n) return static_cast<int>(i);
  return -1;
}
int Task::featureIndex(const std::string& n) const {
  for (std::size_t i = 0; i < features.size(); ++i)
    if (features[i].name == n) return static_cast<int>(i);
  return -1;
}

std::string Task::outputName(const Output& o) const {
  if (o.kind == Output::Kind::Joint) return "joint:" + robot.joints()[static_cast<std::size_t>(o.joint)].name;
  const auto& f = features[static_cast<std::size_t>(o.feature)];
  return f.name + "." + f.coordinate_names[static_cast<std::size_t>(o.coordinate)];
}

Eigen::VectorXd Task::uncertaintyValues() const {
  Eigen::VectorXd v(numUncertain());
  for (int i = 0; i < numUncertain(); ++i) v[i] = uncertainty[static_cast<std::size_t>(i)].value;
  return v;
}

std::vector<int> Task::estimatedIndices() const {
  std::vector<int> idx;
  for (int i = 0; i < numUncertain(); ++i)
    if (uncertainty[static_cast<std::size_t>(i)].estimated) idx.push_back(i);
  return idx;
}

double Task::fadingFactor(const std::string& group) const {
  for (const auto& [name, lambda] : fading_groups)
    if (name == group) return lambda;
  return 1.0;
}

Eigen::VectorXd Task::trueUncertaintyValues() const {
  Eigen::VectorXd v(numUncertain());
  for (int i = 0; i < numUncertain(); ++i) v[i] = uncertainty[static_cast<std::size_t>(i)].trueValue();
  return v;
}

std::string startupBatchProblem(const Task& t) {
  if (t.estimator.startup_batch <= 0) return "";
  if (t.estimator.startup_batch_per_cycle < 2) return "startup_batch_per_cycle must be at least 2";
  for (const auto& u : t.uncertainty)
    if (u.estimated && (u.model != UncertaintyModel::Constant || t.fadingFactor(u.fading_group) != 1.0))
      return "needs every estimated coordinate constant and without fading; '" + u.name + "' is " +
             (u.model != UncertaintyModel::Constant ? "not constant" : "in a fading group");
  return "";
}

void validateTask(const Task& t) {
  auto fail = [&](const std::string& what) { throw ConfigError("task '" + t.name + "': " + what); };
  if (t.q0.size() != t.numJoints())
    fail("q0 has " + std::to_string(t.q0.size()) + " values, the robot has " + std::to_string(t.numJoints()) + " joints");
  if (!t.q0.allFinite()) fail("q0 is not finite");
  for (int i = 0; i < t.numJoints(); ++i) {
    const RobotJoint& j = t.robot.joints()[static_cast<std::size_t>(i)];
    if (j.limits.bounded && (t.q0[i] < j.limits.lower || t.q0[i] > j.limits.upper))
      fail("q0 of joint '" + j.name + "' = " + std::to_string(t.q0[i]) + " is outside its limits [" +
           std::to_string(j.limits.lower) + ", " + std::to_string(j.limits.upper) + "]");
  }
  if (t.joint_weights.size() != t.numJoints() || !(t.joint_weights.array() > 0).all() || !t.joint_weights.allFinite())
    fail("joint weights must be one positive finite number per joint");
  for (const auto& u : t.uncertainty) {
    if (!std::isfinite(u.value)) fail("uncertainty coordinate '" + u.name + "' has no finite value");
    if (u.estimated && !(u.sigma > 0)) fail("estimated uncertainty coordinate '" + u.name + "' needs sigma > 0");
  }
  if (const std::string why = startupBatchProblem(t); !why.empty()) fail("estimator.startup_batch: " + why);
  for (const auto& o : t.objects)
    if (o.chain.numCoordinates() > t.numUncertain()) fail("object '" + o.name + "' uses an unknown uncertainty coordinate");
  for (const auto& f : t.features) {
    if (f.o1 < 0 || f.o1 >= static_cast<int>(t.objects.size()) || f.o2 < 0 ||
        f.o2 >= static_cast<int>(t.objects.size()))
      fail("feature '" + f.name + "' names an unknown object");
    int motions = 0;
    for (int k = 0; k < f.chain.size(); ++k) motions += f.chain[k].type != MotionType::Fixed;
    if (motions != 6 || f.chain.numCoordinates() != 6)
      fail("feature '" + f.name + "' must have exactly six primitive motions with coordinates 0..5");
  }
  for (const auto& c : t.constraints) {
    if (c.output.kind == Output::Kind::Feature &&
        (c.output.feature < 0 || c.output.feature >= t.numFeatures() || c.output.coordinate < 0 || c.output.coordinate > 5))
      fail("constraint '" + c.name + "' has an invalid feature output");
    if (c.output.kind == Output::Kind::Joint && (c.output.joint < 0 || c.output.joint >= t.numJoints()))
      fail("constraint '" + c.name + "' has an invalid joint output");
    if (!(c.weight > 0) || !std::isfinite(c.weight)) fail("constraint '" + c.name + "' needs a positive weight");
    if (!(c.gain >= 0) || !std::isfinite(c.gain)) fail("constraint '" + c.name + "' needs a non-negative gain");
    if (c.priority < 1) fail("constraint '" + c.name + "' needs priority >= 1");
  }
  for (const auto& m : t.measurements) {
    if (m.feature < 0 || m.feature >= t.numFeatures() || m.coordinate < 0 || m.coordinate > 5)
      fail("measurement '" + m.name + "' names an invalid feature coordinate");
    if (!(m.sigma > 0) || !std::isfinite(m.sigma)) fail("measurement '" + m.name + "' needs sigma > 0");
  }
  for (const auto& [name, lambda] : t.fading_groups)
    if (!(lambda >= 1.0) || !std::isfinite(lambda)) fail("fading factor of group '" + name + "' must be >= 1");
  if (!t.estimatedIndices().empty() && t.measurements.empty())
    fail("uncertainty coordinates are estimated but the task has no measurements");
  const auto& s = t.solver;
  if (!(s.damping_threshold >= 0) || !(s.max_damping >= 0) || !(s.rank_tolerance > 0) ||
      !(s.velocity_limit_factor > 0 && s.velocity_limit_factor <= 1))
    fail("solver options out of range");
  if (t.consistency.max_iterations < 1 || !(t.consistency.tolerance > 0)) fail("consistency options out of range");
}

}  // namespace itasc
