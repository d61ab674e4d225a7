#include "itasc/io/task_file.hpp"

#include "itasc/task/feature_kind.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "itasc/error.hpp"
#include "itasc/kinematics/urdf_loader.hpp"

namespace itasc {

namespace {

constexpr double kDeg = M_PI / 180.0;

// A YAML node with its key path, for messages "<file>:<line>: <path>: <what>". The line is the
// line of the node's key where it has one ("gain: -1", "robot:"), else the node's own line.
class Node {
 public:
  Node(YAML::Node n, std::string path, const std::string* source, int line = -1)
      : n_(std::move(n)), path_(std::move(path)), src_(source), line_(line) {
    if (line_ < 0 && n_.IsDefined() && n_.Mark().line >= 0) line_ = n_.Mark().line + 1;
  }

  [[noreturn]] void fail(const std::string& what) const {
    std::string where = *src_;
    if (line_ > 0) where += ":" + std::to_string(line_);
    throw ConfigError(where + ": " + (path_.empty() ? std::string("(top level)") : path_) + ": " + what);
  }
  const std::string& path() const { return path_; }
  bool isMap() const { return n_.IsMap(); }
  bool isSeq() const { return n_.IsSequence(); }
  bool isScalar() const { return n_.IsScalar(); }
  bool isNull() const { return n_.IsNull(); }
  std::size_t size() const { return n_.size(); }

  void requireMap() const {
    if (!n_.IsMap()) fail("expected a map of keys");
  }
  void requireSeq() const {
    if (!n_.IsSequence()) fail("expected a list");
  }
  /// Rejects keys not in `allowed` (typos must not be silently ignored) and keys given twice.
  void allowKeys(std::initializer_list<const char*> allowed) const {
    allowKeys(std::vector<std::string>(allowed.begin(), allowed.end()));
  }
  void allowKeys(const std::vector<std::string>& allowed) const {
    const std::set<std::string> ok(allowed.begin(), allowed.end());
    for (const auto& [key, child] : entries()) {
      if (!ok.count(key)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        child.fail("unknown key (allowed: " + list + ")");
      }
    }
  }
  bool has(const std::string& key) const {
    if (!n_.IsMap() || !n_[key].IsDefined()) return false;
    const Node c = (*this)[key];
    if (c.isNull()) c.fail("has no value");
    return true;
  }
  Node operator[](const std::string& key) const {
    if (!n_.IsMap()) fail("expected a map of keys");
    for (const auto& kv : n_)
      if (kv.first.IsScalar() && kv.first.Scalar() == key) return Node(kv.second, join(key), src_, kv.first.Mark().line + 1);
    return Node(YAML::Node(YAML::NodeType::Undefined), join(key), src_, line_);
  }
  Node at(std::size_t i) const { return Node(n_[i], path_ + "[" + std::to_string(i) + "]", src_); }
  Node required(const std::string& key) const {
    if (!has(key)) fail("missing required key '" + key + "'");
    return (*this)[key];
  }
  /// The entries of a map in file order; every key a plain string, none given twice.
  std::vector<std::pair<std::string, Node>> entries() const {
    requireMap();
    std::vector<std::pair<std::string, Node>> out;
    std::set<std::string> seen;
    for (const auto& kv : n_) {
      const int line = kv.first.Mark().line + 1;
      if (!kv.first.IsScalar()) Node(kv.first, path_, src_, line).fail("a key must be a plain string");
      const std::string key = kv.first.Scalar();
      Node child(kv.second, join(key), src_, line);
      if (!seen.insert(key).second) child.fail("key given twice");
      out.emplace_back(key, child);
    }
    return out;
  }

  double toDouble() const {
    if (!n_.IsScalar()) fail("expected a number");
    double v = 0;
    if (!YAML::convert<double>::decode(n_, v)) fail("expected a number, got '" + n_.Scalar() + "'");
    if (!std::isfinite(v)) fail("must be a finite number, got '" + n_.Scalar() + "'");
    return v;
  }
  std::string toString() const {
    if (!n_.IsScalar()) fail("expected a string");
    return n_.Scalar();
  }
  bool toBool() const {
    bool b = false;
    if (!n_.IsScalar() || !YAML::convert<bool>::decode(n_, b))
      fail("expected true or false, got '" + (n_.IsScalar() ? n_.Scalar() : std::string("a non-scalar")) + "'");
    return b;
  }
  long toInt() const {
    const double v = toDouble();
    if (v != std::floor(v) || std::abs(v) > 9007199254740992.0) fail("expected an integer, got '" + n_.Scalar() + "'");
    return static_cast<long>(v);
  }
  std::vector<double> toDoubles(std::size_t n = 0) const {
    requireSeq();
    if (n != 0 && n_.size() != n) fail("expected a list of " + std::to_string(n) + " numbers, got " + std::to_string(n_.size()));
    std::vector<double> v;
    for (std::size_t i = 0; i < n_.size(); ++i) v.push_back(at(i).toDouble());
    return v;
  }
  bool isNumber() const {
    if (!n_.IsScalar()) return false;
    double v;
    return YAML::convert<double>::decode(n_, v);
  }

  double getDouble(const std::string& key, double def) const { return has(key) ? (*this)[key].toDouble() : def; }
  std::string getString(const std::string& key, const std::string& def) const {
    return has(key) ? (*this)[key].toString() : def;
  }
  /// The key an angle is given under: `key` (rad) or `key_deg` (degrees), not both; "" if none.
  std::string angleKey(const std::string& key) const {
    const std::string kd = key + "_deg";
    if (has(key) && has(kd)) fail("give '" + key + "' or '" + kd + "', not both");
    return has(kd) ? kd : has(key) ? key : "";
  }
  double getAngle(const std::string& key, double def) const {
    const std::string k = angleKey(key);
    if (k.empty()) return def;
    return (*this)[k].toDouble() * (k == key ? 1.0 : kDeg);
  }
  double nonNegativeAngle(const std::string& key, double def) const {
    const double v = getAngle(key, def);
    if (v < 0) (*this)[angleKey(key)].fail("must not be negative");
    return v;
  }
  double positive(const std::string& key, double def) const {
    const double v = getDouble(key, def);
    if (!(v > 0)) (*this)[key].fail("must be positive, got " + fmt(v));
    return v;
  }
  double nonNegative(const std::string& key, double def) const {
    const double v = getDouble(key, def);
    if (!(v >= 0)) (*this)[key].fail("must not be negative, got " + fmt(v));
    return v;
  }
  static std::string fmt(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }

 private:
  std::string join(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  YAML::Node n_;
  std::string path_;
  const std::string* src_;
  int line_ = -1;
};

// A primitive chain written as a list of one-key maps:
//   {tx|ty|tz|rx|ry|rz: <number or coordinate name>}, {rx_deg|ry_deg|rz_deg: number},
//   {xyz: [x, y, z]}, {rpy: [r, p, y]}, {rpy_deg: [...]} (URDF roll-pitch-yaw).
// `coordinate` maps a name to its index (-1: unknown name, an error).
template <typename Lookup>
PrimitiveChain parseChain(const Node& list, Lookup coordinate, const char* what_coordinates) {
  list.requireSeq();
  PrimitiveChain chain;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Node item = list.at(i);
    item.requireMap();
    if (item.size() != 1) item.fail("each primitive is a map with exactly one key (tx, ty, tz, rx, ry, rz, xyz, rpy)");
    const auto [key, val] = item.entries().front();
    static const std::string axes = "xyz";
    if (key == "xyz") {
      const auto v = val.toDoubles(3);
      chain.addFixed(Pose::Translation(Eigen::Vector3d(v[0], v[1], v[2])));
    } else if (key == "rpy" || key == "rpy_deg") {
      auto v = val.toDoubles(3);
      const double s = key == "rpy" ? 1.0 : kDeg;
      chain.addFixed(Pose::Rotation(rotationFromRpy(v[0] * s, v[1] * s, v[2] * s)));
    } else if (key.size() >= 2 && (key[0] == 't' || key[0] == 'r') && axes.find(key[1]) != std::string::npos &&
               (key.size() == 2 || key.substr(2) == "_deg")) {
      const bool deg = key.size() > 2;
      if (deg && key[0] == 't') val.fail("a translation takes metres, not degrees");
      Eigen::Vector3d axis = Eigen::Vector3d::Zero();
      axis[static_cast<Eigen::Index>(axes.find(key[1]))] = 1.0;
      const MotionType type = key[0] == 't' ? MotionType::Prismatic : MotionType::Revolute;
      if (val.isNumber()) {
        const double v = val.toDouble() * (deg ? kDeg : 1.0);
        if (type == MotionType::Prismatic) chain.addFixed(Pose::Translation(axis * v));
        else chain.addFixed(Pose::Rotation(rotationAbout(axis, v)));
      } else {
        if (deg) val.fail("a coordinate name cannot take _deg (coordinates are in radians)");
        const std::string name = val.toString();
        const int c = coordinate(name);
        if (c < 0) val.fail("unknown " + std::string(what_coordinates) + " '" + name + "'");
        chain.addMotion(Pose::Identity(), type, axis, c);
      }
    } else {
      item.fail("unknown primitive '" + key + "' (tx, ty, tz, rx, ry, rz, rx_deg, ry_deg, rz_deg, xyz, rpy, rpy_deg)");
    }
  }
  return chain;
}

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
    if (o.joint < 0) n.fail("unknown joint '" + s.substr(6) + "'");
    return o;
  }
  const auto dot = s.find('.');
  if (dot == std::string::npos) n.fail("expected <feature>.<coordinate> or joint:<name>, got '" + s + "'");
  o.feature = task.featureIndex(s.substr(0, dot));
  if (o.feature < 0) n.fail("unknown feature '" + s.substr(0, dot) + "'");
  const auto& f = task.features[static_cast<std::size_t>(o.feature)];
  o.coordinate = f.coordinateIndex(s.substr(dot + 1));
  if (o.coordinate < 0) {
    std::string list;
    for (const auto& c : f.coordinate_names) list += (list.empty() ? "" : ", ") + c;
    n.fail("feature '" + f.name + "' has no coordinate '" + s.substr(dot + 1) + "' (" + list + ")");
  }
  return o;
}

void parseRobot(const Node& r, const std::string& base_dir, Task& task) {
  r.allowKeys({"urdf", "base", "tip", "q0", "q0_deg", "joint_weights"});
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
  for (int i = 0; i < n; ++i) {
    const auto& l = task.robot.joints()[static_cast<std::size_t>(i)].limits;
    if (l.bounded && (task.q0[i] < l.lower || task.q0[i] > l.upper))
      q0n.at(static_cast<std::size_t>(i)).fail("joint '" + task.robot.joints()[static_cast<std::size_t>(i)].name +
                                                "' starts outside its limits [" + Node::fmt(l.lower) + ", " +
                                                Node::fmt(l.upper) + "]: " + Node::fmt(task.q0[i]));
  }
  task.joint_weights = Eigen::VectorXd::Ones(n);
  if (r.has("joint_weights")) {
    const auto w = r["joint_weights"].toDoubles(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      if (!(w[static_cast<std::size_t>(i)] > 0)) r["joint_weights"].at(static_cast<std::size_t>(i)).fail("must be positive");
      task.joint_weights[i] = w[static_cast<std::size_t>(i)];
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
    std::vector<std::string> allowed = {"type", "o1", "o2", "initial"};
    for (const char* k : kind->keys()) allowed.push_back(k);
    f.allowKeys(allowed);
    const int o1 = object("o1"), o2 = object("o2");
    VirtualKinematicChain v = kind->read(name, o1, o2, NodeFeatureReader(f));
    if (task.featureIndex(name) >= 0) f.fail("feature '" + name + "' is defined twice");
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

void parseConstraints(const Node& list, Task& task) {
  list.requireSeq();
  std::set<std::string> names;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Node c = list.at(i);
    c.allowKeys({"name", "output", "trajectory", "gain", "weight", "priority"});
    Constraint k;
    k.output = parseOutput(c.required("output"), task);
    k.name = c.getString("name", task.outputName(k.output));
    if (!names.insert(k.name).second) c.fail("constraint name '" + k.name + "' is used twice");
    k.trajectory = parseTrajectory(c.required("trajectory"));
    k.gain = c.nonNegative("gain", 10.0);
    k.weight = c.positive("weight", 1.0);
    const long p = c.has("priority") ? c["priority"].toInt() : 1;
    if (p < 1 || p > 100) c["priority"].fail("must be an integer from 1 (highest) to 100");
    k.priority = static_cast<int>(p);
    task.constraints.push_back(std::move(k));
  }
}

void parseMeasurements(const Node& list, Task& task) {
  list.requireSeq();
  std::set<std::string> names;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Node m = list.at(i);
    m.allowKeys({"name", "of", "sigma", "min_range", "max_range"});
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
    task.measurements.push_back(z);
  }
}

}  // namespace

TaskFile parseTaskFileUnchecked(const std::string& text, const std::string& source, const std::string& base_dir);

TaskFile parseTaskFile(const std::string& text, const std::string& source, const std::string& base_dir) {
  try {
    return parseTaskFileUnchecked(text, source, base_dir);
  } catch (const YAML::Exception& e) {  // anything yaml-cpp itself rejects, with its position
    throw ConfigError(source + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

TaskFile parseTaskFileUnchecked(const std::string& text, const std::string& source, const std::string& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(source + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
  const Node top(root, "", &source);
  if (!root.IsMap()) top.fail("a task file is a map with keys robot, objects, features, constraints, ...");
  top.allowKeys({"name", "robot", "uncertainty", "fading", "objects", "features", "constraints", "measurements",
                 "solver", "consistency", "estimator", "runtime", "simulation"});
  TaskFile tf;
  tf.path = source;
  Task& task = tf.task;
  task.name = top.getString("name", std::filesystem::path(source).stem().string());
  parseRobot(top.required("robot"), base_dir, task);
  if (top.has("uncertainty")) parseUncertainty(top["uncertainty"], task);
  if (top.has("fading")) {
    for (const auto& [group, v] : top["fading"].entries()) {
      const double lambda = v.toDouble();
      if (!(lambda >= 1.0)) v.fail("a fading factor must be >= 1, got " + Node::fmt(lambda));
      task.fading_groups.emplace_back(group, lambda);
    }
    for (const auto& [group, _] : task.fading_groups) {
      bool used = false;
      for (const auto& u : task.uncertainty) used = used || u.fading_group == group;
      if (!used) top["fading"][group].fail("no uncertainty coordinate is in fading group '" + group + "'");
    }
  }
  parseObjects(top.required("objects"), task);
  parseFeatures(top.required("features"), task);
  parseConstraints(top.required("constraints"), task);
  if (top.has("measurements")) parseMeasurements(top["measurements"], task);

  if (top.has("solver")) {
    const Node s = top["solver"];
    s.allowKeys({"damping_threshold", "max_damping", "rank_tolerance", "residual_tolerance", "velocity_limit_factor",
                 "cholesky_fast_path"});
    task.solver.damping_threshold = s.nonNegative("damping_threshold", task.solver.damping_threshold);
    task.solver.max_damping = s.nonNegative("max_damping", task.solver.max_damping);
    task.solver.rank_tolerance = s.positive("rank_tolerance", task.solver.rank_tolerance);
    task.solver.residual_tolerance = s.positive("residual_tolerance", task.solver.residual_tolerance);
    task.solver.velocity_limit_factor = s.positive("velocity_limit_factor", task.solver.velocity_limit_factor);
    if (task.solver.velocity_limit_factor > 1) s["velocity_limit_factor"].fail("must be in (0, 1]");
    if (s.has("cholesky_fast_path")) task.solver.cholesky_fast_path = s["cholesky_fast_path"].toBool();
  }
  if (top.has("consistency")) {
    const Node c = top["consistency"];
    c.allowKeys({"max_iterations", "tolerance", "singular_rcond", "degraded_rcond", "closed_form"});
    const long it = c.has("max_iterations") ? c["max_iterations"].toInt() : task.consistency.max_iterations;
    if (it < 1 || it > 1000) c["max_iterations"].fail("must be from 1 to 1000");
    task.consistency.max_iterations = static_cast<int>(it);
    task.consistency.tolerance = c.positive("tolerance", task.consistency.tolerance);
    task.consistency.singular_rcond = c.positive("singular_rcond", task.consistency.singular_rcond);
    task.consistency.degraded_rcond = c.positive("degraded_rcond", task.consistency.degraded_rcond);
    if (c.has("closed_form")) task.consistency.closed_form = c["closed_form"].toBool();
  }
  if (top.has("estimator")) {
    const Node e = top["estimator"];
    e.allowKeys({"gate", "fading_period", "second_order", "second_order_threshold", "second_order_recheck", "iterations",
                 "lockout", "observability_window", "observability_check", "observability_threshold", "startup_batch",
                 "startup_batch_per_cycle"});
    task.estimator.observability_window = e.positive("observability_window", task.estimator.observability_window);
    task.estimator.observability_threshold = e.positive("observability_threshold", task.estimator.observability_threshold);
    if (e.has("observability_check")) {
      const long c = e["observability_check"].toInt();
      if (c < 1 || c > 1000000) e["observability_check"].fail("must be from 1 to 1000000 updates");
      task.estimator.observability_check = static_cast<int>(c);
    }
    if (e.has("lockout")) {
      const long l = e["lockout"].toInt();
      if (l < 1 || l > 100000000) e["lockout"].fail("must be from 1 to 1e8 readings");
      task.estimator.lockout = static_cast<int>(l);
    }
    if (e.has("startup_batch")) {
      const long b = e["startup_batch"].toInt();
      if (b < 0 || b > 1000000) e["startup_batch"].fail("must be from 0 (off) to 1000000 cycles");
      task.estimator.startup_batch = static_cast<int>(b);
    }
    if (e.has("startup_batch_per_cycle")) {
      const long b = e["startup_batch_per_cycle"].toInt();
      if (b < 2 || b > 1000000) e["startup_batch_per_cycle"].fail("must be from 2 to 1000000 stored cycles");
      task.estimator.startup_batch_per_cycle = static_cast<int>(b);
    }
    if (e.has("startup_batch"))
      if (const std::string why = startupBatchProblem(task); !why.empty()) e["startup_batch"].fail(why);
    if (e.has("iterations")) {
      const long it = e["iterations"].toInt();
      if (it < 1 || it > 20) e["iterations"].fail("must be from 1 to 20");
      task.estimator.iterations = static_cast<int>(it);
    }
    task.estimator.gate = e.positive("gate", task.estimator.gate);
    if (e.has("second_order")) {
      const std::string so = e["second_order"].toString();
      using SO = EstimatorOptions::SecondOrder;
      if (so == "auto") task.estimator.second_order = SO::Auto;
      else if (so == "on") task.estimator.second_order = SO::On;
      else if (so == "off") task.estimator.second_order = SO::Off;
      else e["second_order"].fail("expected auto, on or off, got '" + so + "'");
    }
    task.estimator.second_order_threshold = e.positive("second_order_threshold", task.estimator.second_order_threshold);
    if (e.has("second_order_recheck")) {
      const long r = e["second_order_recheck"].toInt();
      if (r < 1 || r > 1000000) e["second_order_recheck"].fail("must be from 1 to 1000000 cycles");
      task.estimator.second_order_recheck = static_cast<int>(r);
    }
    task.estimator.fading_period = e.positive("fading_period", task.estimator.fading_period);
  }
  if (top.has("runtime")) {
    const Node r = top["runtime"];
    r.allowKeys({"watchdog_timeout", "limit_joint_positions"});
    task.runtime.watchdog_timeout = r.nonNegative("watchdog_timeout", task.runtime.watchdog_timeout);
    if (r.has("limit_joint_positions")) task.runtime.limit_joint_positions = r["limit_joint_positions"].toBool();
  }
  if (top.has("simulation")) {
    const Node s = top["simulation"];
    s.allowKeys({"dt", "duration", "seed", "encoder", "measurement_noise", "faults"});
    if (s.has("faults")) {
      const Node fl = s["faults"];
      fl.requireSeq();
      for (std::size_t i = 0; i < fl.size(); ++i) {
        const Node f = fl.at(i);
        f.allowKeys({"type", "measurement", "from", "to", "magnitude"});
        SensorFault sf;
        const std::string type = f.required("type").toString();
        if (type == "dropout") sf.kind = SensorFault::Kind::Dropout;
        else if (type == "outlier") sf.kind = SensorFault::Kind::Outlier;
        else if (type == "nan") sf.kind = SensorFault::Kind::NotANumber;
        else if (type == "inf") sf.kind = SensorFault::Kind::Infinity;
        else if (type == "stop") sf.kind = SensorFault::Kind::Stop;
        else f["type"].fail("unknown fault '" + type + "' (dropout, outlier, nan, inf, stop)");
        const std::string mname = f.required("measurement").toString();
        for (std::size_t j = 0; j < task.measurements.size(); ++j)
          if (task.measurements[j].name == mname) sf.measurement = static_cast<int>(j);
        if (sf.measurement < 0) f["measurement"].fail("unknown measurement '" + mname + "'");
        sf.from = f.nonNegative("from", 0.0);
        sf.to = f.getDouble("to", 1e300);
        if (!(sf.to > sf.from)) f["to"].fail("must be after 'from'");
        sf.magnitude = f.getDouble("magnitude", sf.magnitude);
        tf.simulation.faults.push_back(sf);
      }
    }
    tf.simulation.dt = s.positive("dt", tf.simulation.dt);
    tf.simulation.duration = s.positive("duration", tf.simulation.duration);
    if (const std::string e = simulationStepsError(tf.simulation.dt, tf.simulation.duration); !e.empty())
      s[s.has("duration") ? "duration" : "dt"].fail(e);
    if (s.has("seed")) {
      const long seed = s["seed"].toInt();
      if (seed < 0) s["seed"].fail("must not be negative");
      tf.simulation.seed = static_cast<std::uint64_t>(seed);
    }
    if (s.has("measurement_noise")) tf.simulation.measurement_noise = s["measurement_noise"].toBool();
    if (s.has("encoder")) {
      const Node e = s["encoder"];
      e.allowKeys({"resolution", "noise"});
      tf.simulation.encoder.resolution = e.nonNegative("resolution", 0.0);
      tf.simulation.encoder.noise = e.nonNegative("noise", 0.0);
    }
  }
  if (task.constraints.empty()) top["constraints"].fail("a task needs at least one constraint");
  if (task.measurements.empty())
    for (std::size_t i = 0; i < task.uncertainty.size(); ++i)
      if (task.uncertainty[i].estimated)
        top["uncertainty"].at(i).fail("'" + task.uncertainty[i].name +
                                      "' is estimated, but the task has no measurements to estimate it from");
  try {
    validateTask(task);
  } catch (const ConfigError& e) {
    throw ConfigError(source + ": " + e.what());
  }
  return tf;
}

TaskFile loadTaskFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return parseTaskFile(text.str(), path, dir.empty() ? "." : dir);
}

std::string simulationStepsError(double dt, double duration) {
  const double steps = duration / dt;
  const std::string what = " (duration " + Node::fmt(duration) + " s, dt " + Node::fmt(dt) + " s)";
  if (steps < 1) return "the run is shorter than one step" + what;
  if (steps > 1e8) return "more than 1e8 steps" + what;
  return {};
}

}  // namespace itasc
