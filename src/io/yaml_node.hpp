#pragma once
// The task file's YAML node helper (private to src/io/): a node with its key path and line, for
// messages "<file>:<line>: <path>: <what>", typed reads with range checks, and the primitive-chain
// syntax shared by objects and custom features.

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "itasc/error.hpp"
#include "itasc/kinematics/primitive_chain.hpp"

namespace itasc::detail {

inline constexpr double kDeg = M_PI / 180.0;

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
  /// An integer key in [lo, hi] (`range`: the message where it is not), `def` where absent.
  int intIn(const std::string& key, int def, long lo, long hi, const std::string& range) const {
    if (!has(key)) return def;
    const long v = (*this)[key].toInt();
    if (v < lo || v > hi) (*this)[key].fail(range);
    return static_cast<int>(v);
  }
  /// The node at a key path below this one ("robot.q0[1]", "features.b"), as far as it exists
  /// (a key given in degrees, "q0_deg", stands for its plain name): where to report a rule of
  /// the assembled task (taskProblem).
  Node find(const std::string& path) const {
    Node n = *this;
    std::size_t i = 0;
    while (i < path.size()) {
      if (path[i] == '.') ++i;
      if (path[i] == '[') {
        const std::size_t close = path.find(']', i);
        const std::size_t k = std::stoul(path.substr(i + 1, close - i - 1));
        if (!n.isSeq() || k >= n.size()) return n;
        n = n.at(k);
        i = close + 1;
        continue;
      }
      const std::size_t end = path.find_first_of(".[", i);
      const std::string key = path.substr(i, end == std::string::npos ? std::string::npos : end - i);
      if (!n.isMap()) return n;
      if (n.has(key)) n = n[key];
      else if (n.has(key + "_deg")) n = n[key + "_deg"];
      else return n;
      i = end == std::string::npos ? path.size() : end;
    }
    return n;
  }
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
    if (!YAML::convert<double>::decode(n_, v)) {
      if (outOfRange(n_.Scalar())) fail("'" + n_.Scalar() + "' is out of range (a double holds magnitudes up to 1.8e308)");
      fail("expected a number, got '" + n_.Scalar() + "'");
    }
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
  /// A number, or a numeral beyond a double's range (so that toDouble names it).
  bool isNumber() const {
    if (!n_.IsScalar()) return false;
    double v;
    return YAML::convert<double>::decode(n_, v) || outOfRange(n_.Scalar());
  }
  /// A decimal numeral beyond a double's largest value ("1e400", "-2e308"): yaml-cpp's decode
  /// fails on it (a tiny one, "1e-400", decodes to 0).
  static bool outOfRange(const std::string& s) {
    const char* first = s.data();
    const char* last = first + s.size();
    if (first != last && *first == '+') ++first;
    long double v = 0;  // x86's long double reaches 1e4932
    const auto [ptr, ec] = std::from_chars(first, last, v);
    return ptr == last && (ec == std::errc::result_out_of_range || std::abs(v) > 1.7976931348623157e308L);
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


}  // namespace itasc::detail
