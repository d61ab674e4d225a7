// The task model's sections of a task file: robot, uncertainty, fading, objects, features,
// constraints, measurements (docs/task-file.md).
#include <cmath>
#include <filesystem>
#include <limits>

#include "itasc/kinematics/urdf_loader.hpp"
#include "itasc/task/feature_kind.hpp"
#include "task_file_sections.hpp"

namespace itasc::detail {

namespace {
Trajectory parseTrajectory(const Node& n) {
  if (n.isNumber()) return Trajectory::constant(n.toDouble());
  n.requireMap();
  const std::string type = n.required("type").toString();
  if (type == "constant") {
    n.allowKeys({"type", "value", "value_deg"});
    if (!n.has("value") && !n.has("value_deg")) n.fail("missing required key 'value'");
    return Trajectory::constant(n.getAngle("value", 0));
  }
  if (type == "ramp") {
    n.allowKeys({"type", "from", "to", "t_start", "t_end"});
    const double t0 = n.required("t_start").toDouble(), t1 = n.required("t_end").toDouble();
    if (!(t1 > t0)) n["t_end"].fail("must be after t_start");
    return Trajectory::ramp(n.required("from").toDouble(), n.required("to").toDouble(), t0, t1);
  }
  if (type == "sine" || type == "lissajous") {
    n.allowKeys({"type", "amplitude", "period", "phase", "phase_deg", "offset"});
    const double period = n.required("period").toDouble();
    if (!(period > 0)) n["period"].fail("must be positive, got " + Node::fmt(period));
    return Trajectory::sine(n.required("amplitude").toDouble(), period, n.getAngle("phase", 0.0), n.getDouble("offset", 0.0));
  }
  if (type == "table") {
    n.allowKeys({"type", "times", "values"});
    const auto t = n.required("times").toDoubles(), v = n.required("values").toDoubles();
    if (t.size() != v.size() || t.empty()) n.fail("times and values must be non-empty lists of equal length");
    for (std::size_t i = 1; i < t.size(); ++i)
      if (!(t[i] > t[i - 1])) n["times"].at(i).fail("times must increase strictly");
    return Trajectory::table(t, v);
  }
  n["type"].fail("unknown trajectory type '" + type + "' (constant, ramp, sine, table)");
}

// "a.x" -> feature a, coordinate x; "joint:joint1" -> a joint.
Output parseOutput(const Node& n, const Task& task) {
  const std::string s = n.toString();
  Output o;
  if (s.rfind("joint:", 0) == 0) {
    o.kind = Output::Kind::Joint;
    o.joint = task.robot.jointIndex(s.substr(6));
    for (const JointCoupling& c : task.robot.couplings())
      if (o.joint < 0 && c.joint == s.substr(6))
        n.fail("joint '" + c.joint + "' is a mimic of joint '" + task.robot.joints()[static_cast<std::size_t>(c.master)].name +
               "', not a joint coordinate (use joint:" + task.robot.joints()[static_cast<std::size_t>(c.master)].name + ")");
    if (o.joint < 0) n.fail("unknown joint '" + s.substr(6) + "'");
    return o;
  }
  const auto dot = s.find('.');
  if (dot == std::string::npos) n.fail("expected <feature>.<coordinate> or joint:<name>, got '" + s + "'");
  o.feature = task.featureIndex(s.substr(0, dot));
  if (o.feature < 0) n.fail("unknown feature '" + s.substr(0, dot) + "'");
  const auto& f = task.features[static_cast<std::size_t>(o.feature)];
  o.coordinate = f.coordinateIndex(s.substr(dot + 1));
  if (o.coordinate >= 0) return o;
  // An output its kind derives from the coordinates (FeatureKind::derivedOutputs).
  const std::vector<const char*> derived = f.kind->derivedOutputs();
  for (std::size_t i = 0; i < derived.size(); ++i)
    if (s.substr(dot + 1) == derived[i]) {
      o.kind = Output::Kind::Derived;
      o.derived = static_cast<int>(i);
      return o;
    }
  std::string list;
  for (const auto& c : f.coordinate_names) list += (list.empty() ? "" : ", ") + c;
  for (const char* d : derived) list += std::string(", ") + d;
  n.fail("feature '" + f.name + "' has no coordinate or output '" + s.substr(dot + 1) + "' (" + list + ")");
}

}  // namespace

void parseRobot(const Node& r, const std::string& base_dir, Task& task) {
  r.allowKeys({"urdf", "base", "tip", "q0", "q0_deg", "joint_weights", "velocity_limits", "acceleration_limits"});
  const Node urdf = r.required("urdf");
  std::filesystem::path p = urdf.toString();
  if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
  try {
    task.robot = loadUrdf(p.lexically_normal().string(), r.getString("base", ""), r.getString("tip", ""));
  } catch (const ConfigError& e) {
    urdf.fail(e.what());
  }
  const int n = task.robot.numJoints();
  if (r.has("q0") && r.has("q0_deg")) r.fail("give 'q0' or 'q0_deg', not both");
  if (!r.has("q0") && !r.has("q0_deg")) r.fail("missing required key 'q0'");
  const Node q0n = r.has("q0") ? r["q0"] : r["q0_deg"];
  const auto q0 = q0n.toDoubles();
  if (static_cast<int>(q0.size()) != n)
    q0n.fail("expected " + std::to_string(n) + " values (one per joint of '" + task.robot.name() + "'), got " +
             std::to_string(q0.size()));
  task.q0 = Eigen::Map<const Eigen::VectorXd>(q0.data(), n);
  if (r.has("q0_deg"))  // degrees for revolute joints; prismatic joints stay in metres
    for (int i = 0; i < n; ++i)
      if (task.robot.joints()[static_cast<std::size_t>(i)].type == MotionType::Revolute) task.q0[i] *= kDeg;
  task.joint_weights = Eigen::VectorXd::Ones(n);
  if (r.has("joint_weights")) {
    const auto w = r["joint_weights"].toDoubles(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      task.joint_weights[i] = w[static_cast<std::size_t>(i)];
    }
  }
  // One number for every joint, or one per joint.
  task.acceleration_limits = Eigen::VectorXd::Constant(n, Task::kDefaultAcceleration);
  if (r.has("acceleration_limits")) {
    const Node a = r["acceleration_limits"];
    if (a.isScalar()) {
      const double v = a.toDouble();
      if (!(v > 0) || !std::isfinite(v)) a.fail("must be positive and finite");
      task.acceleration_limits.setConstant(v);
    } else {
      const auto v = a.toDoubles(static_cast<std::size_t>(n));
      task.acceleration_limits = Eigen::Map<const Eigen::VectorXd>(v.data(), n);
    }
  }
  if (r.has("velocity_limits")) {  // replaces the URDF's (where it has none: velocity="0" or no <limit>)
    const Node list = r["velocity_limits"];
    const auto v = list.toDoubles(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      if (!(v[static_cast<std::size_t>(i)] > 0)) list.at(static_cast<std::size_t>(i)).fail("must be positive, got " + Node::fmt(v[static_cast<std::size_t>(i)]));
      task.robot.setVelocityLimit(i, v[static_cast<std::size_t>(i)]);
    }
  }
}

void parseUncertainty(const Node& list, Task& task) {
  list.requireSeq();
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Node u = list.at(i);
    u.allowKeys({"name", "value", "value_deg", "estimated", "sigma", "sigma_deg", "true", "true_deg", "model",
                 "process_noise", "velocity", "fading_group"});
    UncertaintyCoordinate c;
    c.name = u.required("name").toString();
    if (task.uncertaintyIndex(c.name) >= 0) u["name"].fail("uncertainty coordinate '" + c.name + "' is defined twice");
    if (!u.has("value") && !u.has("value_deg")) u.fail("missing required key 'value'");
    c.value = u.getAngle("value", 0);
    c.estimated = u.has("estimated") && u["estimated"].toBool();
    c.sigma = u.nonNegativeAngle("sigma", 0);
    if (c.estimated && !(c.sigma > 0)) u.fail("an estimated coordinate needs 'sigma' (or 'sigma_deg') > 0");
    // A prior covariance of sane scale: P = sigma^2 from 1e-18 to 1e4 keeps the Joseph-form
    // update and the Cholesky checks in double precision (sigma 1e30 ran the estimate to -4e9 m).
    if (c.estimated && (c.sigma < 1e-9 || c.sigma > 100))
      u[u.has("sigma_deg") ? "sigma_deg" : "sigma"].fail("a prior standard deviation of " + Node::fmt(c.sigma) +
                                                        " m or rad is outside the sane range 1e-9 to 100");
    if (u.has("true") || u.has("true_deg")) c.true_value = u.getAngle("true", 0);
    const std::string model = u.getString("model", "constant");
    if (model == "constant") c.model = UncertaintyModel::Constant;
    else if (model == "random_walk") c.model = UncertaintyModel::RandomWalk;
    else if (model == "velocity") c.model = UncertaintyModel::Velocity;
    else u["model"].fail("unknown model '" + model + "' (constant, random_walk, velocity)");
    c.process_noise = u.nonNegative("process_noise", 0.0);
    if (c.model == UncertaintyModel::Constant && c.process_noise > 0)
      u["process_noise"].fail("a constant coordinate has no process noise (use model: random_walk)");
    c.velocity = u.getDouble("velocity", 0.0);
    if (c.model != UncertaintyModel::Velocity && c.velocity != 0) u["velocity"].fail("needs model: velocity");
    c.fading_group = u.getString("fading_group", "");
    task.uncertainty.push_back(c);
  }
}

void parseObjects(const Node& map, Task& task) {
  for (const auto& [name, o] : map.entries()) {
    o.allowKeys({"parent", "frame"});
    ObjectFrame obj;
    obj.name = name;
    if (name == "world") o.fail("'world' is reserved for the world frame");
    obj.parent = o.getString("parent", "world");
    if (obj.parent != "world") {
      try {
        obj.link = task.robot.linkIndex(obj.parent);
      } catch (const std::invalid_argument& e) {
        o["parent"].fail(e.what());
      }
    }
    if (o.has("frame"))
      obj.chain = parseChain(o["frame"], [&](const std::string& c) { return task.uncertaintyIndex(c); },
                             "uncertainty coordinate");
    task.objects.push_back(std::move(obj));
  }
  task.objects.insert(task.objects.begin(), ObjectFrame{"world", "world", -1, {}});
}

namespace {
// A feature kind's view of its task-file entry: errors name the file, line and key.
class NodeFeatureReader final : public FeatureReader {
 public:
  explicit NodeFeatureReader(const Node& entry) : f_(entry) {}
  bool has(const char* key) const override { return f_.has(key); }
  double positive(const char* key) const override {
    if (!f_.has(key)) f_.fail(std::string("missing required key '") + key + "'");
    return f_.positive(key, 0.0);
  }
  std::vector<std::string> names(const char* key, std::size_t n) const override {
    const Node list = f_.required(key);
    std::vector<std::string> v;
    if (!list.isSeq()) return v;
    if (n != 0 && list.size() != n)
      list.fail("expected a list of " + std::to_string(n) + " names, got " + std::to_string(list.size()));
    for (std::size_t i = 0; i < list.size(); ++i) v.push_back(list.at(i).toString());
    return v;
  }
  std::vector<double> numbers(const char* key, std::size_t n) const override { return f_.required(key).toDoubles(n); }
  PrimitiveChain chain(const char* key, const std::function<int(const std::string&)>& coordinate) const override {
    return parseChain(f_.required(key), coordinate, "feature coordinate");
  }
  [[noreturn]] void fail(const char* key, const std::string& what) const override {
    if (key) f_[key].fail(what);
    f_.fail(what);
  }
  [[noreturn]] void failAt(const char* key, std::size_t i, const std::string& what) const override {
    f_[key].at(i).fail(what);
  }

 private:
  const Node& f_;
};

}  // namespace

void parseFeatures(const Node& map, Task& task) {
  for (const auto& entry : map.entries()) {
    const std::string& name = entry.first;  // not a structured binding: the lambdas below capture it
    const Node& f = entry.second;
    f.requireMap();
    const std::string type = f.required("type").toString();
    auto object = [&](const char* key) {
      const std::string on = f.required(key).toString();
      const int i = task.objectIndex(on);
      if (i < 0) f[key].fail("unknown object '" + on + "'");
      return i;
    };
    // The feature's kind reads its own keys (feature_kind.hpp): the parser knows no type.
    const FeatureKind* kind = findFeatureKind(type);
    if (!kind) f["type"].fail("unknown feature type '" + type + "' (" + featureKindNames() + ")");
    std::vector<std::string> allowed = {"type", "o1", "o2", "initial", "on_loss"};
    for (const char* k : kind->keys()) allowed.push_back(k);
    f.allowKeys(allowed);
    const int o1 = object("o1"), o2 = object("o2");
    VirtualKinematicChain v = kind->read(name, o1, o2, NodeFeatureReader(f));
    if (task.featureIndex(name) >= 0) f.fail("feature '" + name + "' is defined twice");
    if (f.has("on_loss")) {
      const std::string p = f["on_loss"].toString();
      if (p == "drop") v.on_loss = LossPolicy::Drop;
      else if (p == "hold") v.on_loss = LossPolicy::Hold;
      else f["on_loss"].fail("unknown policy '" + p + "' (drop, hold)");
    }
    if (f.has("initial")) {
      const Node init = f["initial"];
      for (const auto& [cname, val] : init.entries()) {
        std::string base = cname;
        double scale = 1.0;
        if (base.size() > 4 && base.substr(base.size() - 4) == "_deg") {
          base = base.substr(0, base.size() - 4);
          scale = kDeg;
        }
        const int c = v.coordinateIndex(base);
        if (c < 0) val.fail("feature '" + name + "' has no coordinate '" + base + "'");
        if (scale != 1.0) {
          bool rotation = false;
          for (int k = 0; k < v.chain.size(); ++k)
            rotation |= v.chain[k].coordinate == c && v.chain[k].type == MotionType::Revolute;
          if (!rotation) val.fail("coordinate '" + base + "' is a length: degrees do not apply");
        }
        v.initial[c] = val.toDouble() * scale;
      }
    }
    task.features.push_back(std::move(v));
  }
}

// bounds: [lo, hi]; an element null (~) or -.inf / .inf for no bound on that side.
static void parseBounds(const Node& n, double& lo, double& hi) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (!n.isSeq() || n.size() != 2) n.fail("expected [lower, upper] (a list of 2 numbers; null or -.inf/.inf for no bound)");
  double v[2] = {-kInf, kInf};
  for (std::size_t i = 0; i < 2; ++i) {
    const Node e = n.at(i);
    if (e.isNull()) continue;
    const std::string s = e.isScalar() ? e.toString() : std::string();
    const bool inf = s == ".inf" || s == "+.inf" || s == ".Inf" || s == ".INF" || s == "+.Inf" || s == "+.INF";
    const bool minus_inf = s == "-.inf" || s == "-.Inf" || s == "-.INF";
    if (inf || minus_inf) {
      if ((i == 0) != minus_inf) e.fail(i == 0 ? "a lower bound may be -.inf, not .inf" : "an upper bound may be .inf, not -.inf");
      continue;
    }
    v[i] = e.toDouble();
  }
  if (!(v[0] <= v[1])) n.fail("lower bound " + Node::fmt(v[0]) + " exceeds upper bound " + Node::fmt(v[1]));
  if (std::isinf(v[0]) && std::isinf(v[1])) n.fail("at least one bound must be finite");
  lo = v[0];
  hi = v[1];
}

void parseConstraints(const Node& list, Task& task) {
  list.requireSeq();
  std::set<std::string> names;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Node c = list.at(i);
    c.allowKeys({"name", "output", "trajectory", "gain", "weight", "priority", "bounds", "bounds_deg", "bounds_gain"});
    Constraint k;
    k.output = parseOutput(c.required("output"), task);
    k.name = c.getString("name", task.outputName(k.output));
    if (!names.insert(k.name).second) c.fail("constraint name '" + k.name + "' is used twice");
    if (c.has("bounds") && c.has("bounds_deg")) c["bounds_deg"].fail("give bounds or bounds_deg, not both");
    const bool bounded = c.has("bounds") || c.has("bounds_deg");
    if (!bounded || c.has("trajectory")) k.trajectory = parseTrajectory(c.required("trajectory"));
    k.gain = c.nonNegative("gain", 10.0);
    k.weight = c.positive("weight", 1.0);
    const long p = c.has("priority") ? c["priority"].toInt() : 1;
    if (p < 1 || p > 100) c["priority"].fail("must be an integer from 1 (highest) to 100");
    k.priority = static_cast<int>(p);
    if (!bounded) {
      if (c.has("bounds_gain")) c["bounds_gain"].fail("applies to a constraint with 'bounds' only");
      task.constraints.push_back(std::move(k));
      continue;
    }
    // bounds: [lo, hi], an inequality row (docs/task-file.md "constraints"); beside a
    // trajectory, a second constraint '<name>_bounds' on the same output and priority.
    Constraint b = k;
    b.inequality = true;
    b.gain = c.positive("bounds_gain", c.has("gain") ? k.gain : 10.0);
    if (c.has("bounds")) {
      parseBounds(c["bounds"], b.lower, b.upper);
    } else {  // degrees, for an angle output
      parseBounds(c["bounds_deg"], b.lower, b.upper);
      b.lower *= M_PI / 180.0;
      b.upper *= M_PI / 180.0;
    }
    if (c.has("trajectory")) {
      b.name = k.name + "_bounds";
      if (!names.insert(b.name).second) c.fail("constraint name '" + b.name + "' is used twice");
      task.constraints.push_back(std::move(k));
    }
    task.constraints.push_back(std::move(b));
  }
}

void parseMeasurements(const Node& list, Task& task) {
  list.requireSeq();
  std::set<std::string> names;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Node m = list.at(i);
    m.allowKeys({"name", "of", "sigma", "min_range", "max_range", "on_timeout"});
    Measurement z;
    const Output o = parseOutput(m.required("of"), task);
    if (o.kind != Output::Kind::Feature) m["of"].fail("a measurement is a feature coordinate (<feature>.<coordinate>)");
    z.feature = o.feature;
    z.coordinate = o.coordinate;
    z.name = m.getString("name", task.outputName(o));
    if (!names.insert(z.name).second) m.fail("measurement name '" + z.name + "' is used twice");
    z.sigma = m.positive("sigma", 1e-3);
    z.min_range = m.nonNegative("min_range", 0.0);
    z.max_range = m.positive("max_range", 1e300);
    if (!(z.max_range > z.min_range)) m["max_range"].fail("must exceed min_range");
    if (m.has("on_timeout")) {
      const std::string a = m["on_timeout"].toString();
      if (a == "drop_measurement") z.on_timeout = TimeoutAction::DropMeasurement;
      else if (a == "drop_feature") z.on_timeout = TimeoutAction::DropFeature;
      else if (a == "hold") z.on_timeout = TimeoutAction::Hold;
      else m["on_timeout"].fail("unknown action '" + a + "' (drop_measurement, drop_feature, hold)");
    }
    task.measurements.push_back(z);
  }
}

void parseFading(const Node& fading, Task& task) {
  for (const auto& [group, v] : fading.entries()) task.fading_groups.emplace_back(group, v.toDouble());
}

}  // namespace itasc::detail
