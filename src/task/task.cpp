#include "itasc/task/task.hpp"

#include <cmath>
#include <cstdio>

#include "itasc/error.hpp"
#include "itasc/task/feature_kind.hpp"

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
  if (o.kind == Output::Kind::Derived) return f.name + "." + f.kind->derivedOutputs()[static_cast<std::size_t>(o.derived)];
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
  if (t.estimator.type == EstimatorOptions::Type::Smoother ||
      (t.estimator.hand_over && t.estimator.hand_over_to == EstimatorOptions::Type::Smoother))
    return "not with estimator type smoother: the smoother re-linearises its window itself (a window over the "
           "first cycles is the start-up batch), and each pass of the batch would empty that window";
  for (const auto& u : t.uncertainty)
    if (u.estimated && (u.model != UncertaintyModel::Constant || t.fadingFactor(u.fading_group) != 1.0))
      return "needs every estimated coordinate constant and without fading; '" + u.name + "' is " +
             (u.model != UncertaintyModel::Constant ? "not constant" : "in a fading group");
  return "";
}

namespace {
std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}
std::string at(const char* list, std::size_t i) { return std::string(list) + "[" + std::to_string(i) + "]"; }
}  // namespace

std::optional<TaskProblem> taskProblem(const Task& t) {
  using P = std::optional<TaskProblem>;
  auto problem = [](std::string path, std::string what) { return P(TaskProblem{std::move(path), std::move(what)}); };
  if (t.q0.size() != t.numJoints())
    return problem("robot.q0", "expected " + std::to_string(t.numJoints()) + " values (one per joint of '" +
                                   t.robot.name() + "'), got " + std::to_string(t.q0.size()));
  for (int i = 0; i < t.numJoints(); ++i) {
    const RobotJoint& j = t.robot.joints()[static_cast<std::size_t>(i)];
    const std::size_t k = static_cast<std::size_t>(i);
    if (!std::isfinite(t.q0[i])) return problem(at("robot.q0", k), "not a finite number");
    if (j.limits.bounded && (t.q0[i] < j.limits.lower || t.q0[i] > j.limits.upper))
      return problem(at("robot.q0", k), "joint '" + j.name + "' starts outside its limits [" + num(j.limits.lower) + ", " +
                                            num(j.limits.upper) + "]: " + num(t.q0[i]));
  }
  if (t.joint_weights.size() != t.numJoints())
    return problem("robot.joint_weights", "expected " + std::to_string(t.numJoints()) + " values, got " +
                                              std::to_string(t.joint_weights.size()));
  for (int i = 0; i < t.numJoints(); ++i)
    if (!(t.joint_weights[i] > 0) || !std::isfinite(t.joint_weights[i]))
      return problem(at("robot.joint_weights", static_cast<std::size_t>(i)), "must be positive");
  // Empty: the default for every joint (a task built in code).
  if (t.acceleration_limits.size() != 0 && t.acceleration_limits.size() != t.numJoints())
    return problem("robot.acceleration_limits", "expected one number or " + std::to_string(t.numJoints()) +
                                                    " values, got " + std::to_string(t.acceleration_limits.size()));
  for (int i = 0; i < t.acceleration_limits.size(); ++i)
    if (!(t.acceleration_limits[i] > 0) || !std::isfinite(t.acceleration_limits[i]))
      return problem(at("robot.acceleration_limits", static_cast<std::size_t>(i)), "must be positive and finite");
  if (!(t.runtime.joint_limit_margin >= 0) || !std::isfinite(t.runtime.joint_limit_margin))
    return problem("runtime.joint_limit_margin", "must be >= 0 and finite");
  if (!(t.runtime.transition_time > 0) || !std::isfinite(t.runtime.transition_time))
    return problem("runtime.transition_time", "the velocity ramp must last a positive, finite time (s), got " +
                                                  num(t.runtime.transition_time));
  if (!(t.runtime.rejoin_time > 0) || !std::isfinite(t.runtime.rejoin_time))
    return problem("runtime.rejoin_time", "must be positive and finite (s)");
  if (!(t.runtime.rejoin_speed > 0) || !std::isfinite(t.runtime.rejoin_speed))
    return problem("runtime.rejoin_speed", "must be positive and finite (m/s)");
  if (!(t.runtime.reacquire_time >= 0) || !std::isfinite(t.runtime.reacquire_time))
    return problem("runtime.reacquire_time", "must be >= 0 and finite (s)");
  for (std::size_t i = 0; i < t.runtime.required.size(); ++i) {
    const int f = t.runtime.required[i];
    if (f < 0 || f >= t.numFeatures()) return problem(at("runtime.required", i), "not a feature of the task");
    for (std::size_t k = 0; k < i; ++k)
      if (t.runtime.required[k] == f) return problem(at("runtime.required", i), "feature listed twice");
  }
  for (std::size_t i = 0; i < t.uncertainty.size(); ++i) {
    const UncertaintyCoordinate& u = t.uncertainty[i];
    if (!std::isfinite(u.value)) return problem(at("uncertainty", i), "'" + u.name + "' has no finite value");
    if (u.estimated && !(u.sigma > 0)) return problem(at("uncertainty", i), "an estimated coordinate needs sigma > 0");
    if (u.estimated && t.measurements.empty())
      return problem(at("uncertainty", i), "'" + u.name + "' is estimated, but the task has no measurements to estimate it from");
  }
  for (const auto& [group, lambda] : t.fading_groups) {
    if (!(lambda >= 1.0) || !std::isfinite(lambda))
      return problem("fading." + group, "a fading factor must be >= 1, got " + num(lambda));
    bool used = false;
    for (const auto& u : t.uncertainty) used = used || u.fading_group == group;
    if (!used) return problem("fading." + group, "no uncertainty coordinate is in fading group '" + group + "'");
  }
  if (const std::string why = startupBatchProblem(t); !why.empty()) return problem("estimator.startup_batch", why);
  for (const auto& o : t.objects)
    if (o.chain.numCoordinates() > t.numUncertain())
      return problem("objects." + o.name, "object '" + o.name + "' uses an unknown uncertainty coordinate");
  for (const auto& f : t.features) {
    if (f.o1 < 0 || f.o1 >= static_cast<int>(t.objects.size()) || f.o2 < 0 || f.o2 >= static_cast<int>(t.objects.size()))
      return problem("features." + f.name, "feature '" + f.name + "' names an unknown object");
    int motions = 0;
    for (int k = 0; k < f.chain.size(); ++k) motions += f.chain[k].type != MotionType::Fixed;
    if (motions != 6 || f.chain.numCoordinates() != 6)
      return problem("features." + f.name, "feature '" + f.name + "' must have exactly six primitive motions with coordinates 0..5");
  }
  if (t.constraints.empty()) return problem("constraints", "a task needs at least one constraint");
  for (std::size_t i = 0; i < t.constraints.size(); ++i) {
    const Constraint& c = t.constraints[i];
    if (c.output.kind == Output::Kind::Feature &&
        (c.output.feature < 0 || c.output.feature >= t.numFeatures() || c.output.coordinate < 0 || c.output.coordinate > 5))
      return problem(at("constraints", i), "constraint '" + c.name + "' has an invalid feature output");
    if (c.output.kind == Output::Kind::Derived &&
        (c.output.feature < 0 || c.output.feature >= t.numFeatures() || c.output.derived < 0 ||
         c.output.derived >= static_cast<int>(t.features[static_cast<std::size_t>(c.output.feature)].kind->derivedOutputs().size())))
      return problem(at("constraints", i), "constraint '" + c.name + "' has an invalid derived output");
    if (c.output.kind == Output::Kind::Joint && (c.output.joint < 0 || c.output.joint >= t.numJoints()))
      return problem(at("constraints", i), "constraint '" + c.name + "' has an invalid joint output");
    if (!(c.weight > 0) || !std::isfinite(c.weight)) return problem(at("constraints", i) + ".weight", "must be positive");
    if (!(c.gain >= 0) || !std::isfinite(c.gain)) return problem(at("constraints", i) + ".gain", "must not be negative");
    if (c.priority < 1) return problem(at("constraints", i) + ".priority", "must be at least 1");
    if (c.inequality && (!(c.lower <= c.upper) || (std::isinf(c.lower) && c.lower > 0) || (std::isinf(c.upper) && c.upper < 0)))
      return problem(at("constraints", i) + ".bounds", "needs lower <= upper");
    if (c.inequality && !(c.gain > 0)) return problem(at("constraints", i) + ".gain", "a bound's damper gain must be positive");
  }
  for (std::size_t i = 0; i < t.measurements.size(); ++i) {
    const Measurement& m = t.measurements[i];
    if (m.feature < 0 || m.feature >= t.numFeatures() || m.coordinate < 0 || m.coordinate > 5)
      return problem(at("measurements", i), "measurement '" + m.name + "' names an invalid feature coordinate");
    if (!(m.sigma > 0) || !std::isfinite(m.sigma)) return problem(at("measurements", i) + ".sigma", "must be positive");
  }
  const auto& s = t.solver;
  if (!(s.damping_threshold >= 0) || !(s.max_damping >= 0) || !(s.rank_tolerance > 0) ||
      !(s.velocity_limit_factor > 0 && s.velocity_limit_factor <= 1))
    return problem("solver", "options out of range");
  if (t.consistency.max_iterations < 1 || !(t.consistency.tolerance > 0)) return problem("consistency", "options out of range");
  return std::nullopt;
}

const char* toString(TimeoutAction a) {
  switch (a) {
    case TimeoutAction::DropMeasurement: return "drop_measurement";
    case TimeoutAction::DropFeature: return "drop_feature";
    case TimeoutAction::Hold: return "hold";
  }
  return "?";
}

void validateTask(const Task& t) {
  if (const auto p = taskProblem(t)) throw ConfigError("task '" + t.name + "': " + p->path + ": " + p->what);
}

}  // namespace itasc
