#include "itasc/kinematics/urdf_loader.hpp"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "itasc/error.hpp"

namespace itasc {

namespace {

// --- strict, locale-independent number parsing -----------------------------------------------

// Ok, not a number, or beyond a double's largest value ("1e400"). A numeral too small for a
// double ("1e-400") is rounded to 0 or a subnormal, as urdfdom's own reading does.
enum class Parsed { Ok, NotANumber, OutOfRange };

Parsed parseDouble(const std::string& token, double& value) {
  const char* first = token.data();
  const char* last = first + token.size();
  if (first != last && *first == '+') ++first;
  auto [ptr, ec] = std::from_chars(first, last, value);
  if (ptr != last) return Parsed::NotANumber;
  if (ec == std::errc::result_out_of_range) {
    long double wide = 0;  // x86's long double reaches 1e4932: tells overflow from underflow
    std::from_chars(first, last, wide);
    if (std::abs(wide) > 1.0L) return Parsed::OutOfRange;
    value = static_cast<double>(wide);
    return Parsed::Ok;
  }
  return ec == std::errc() ? Parsed::Ok : Parsed::NotANumber;
}

std::vector<std::string> splitWhitespace(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string tok;
  while (in >> tok) out.push_back(tok);
  return out;
}

// TinyXML 2.6.2 (Debian's, used by urdfdom) trusts UTF-8 lead bytes: a lead byte that is not
// followed by its continuation bytes makes it step over the string's terminating NUL and read
// past the buffer (found by fuzz_urdf). So the text must be well-formed UTF-8 (RFC 3629: no
// overlong forms, no surrogates, at most U+10FFFF) without NUL bytes before TinyXML sees it.
// Throws ConfigError naming the line and column (in bytes, from 1) of the lead byte of the
// first ill-formed sequence (the byte itself for a NUL or a stray byte). Lines end at '\n'.
void checkUtf8Text(const std::string& text, const std::string& source) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  std::size_t line = 1, line_start = 0;
  for (std::size_t i = 0; i < n;) {
    const unsigned char c = s[i];
    std::size_t len = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (c == 0) {
      len = 0;
    } else if (c < 0x80) {
      len = 1;
    } else if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;  // no overlong forms
      if (c == 0xED) hi = 0x9F;  // no surrogates
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;  // at most U+10FFFF
    }
    bool ok = len > 0 && i + len <= n;
    for (std::size_t k = 1; ok && k < len; ++k) {
      const unsigned char b = s[i + k];
      ok = k == 1 ? (b >= lo && b <= hi) : (b >= 0x80 && b <= 0xBF);
    }
    if (!ok) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned>(c));
      std::string msg = source;
      msg.append(":").append(std::to_string(line)).append(":").append(std::to_string(i - line_start + 1));
      msg.append(c == 0 ? ": a NUL byte: a URDF file is UTF-8 text"
                        : std::string(": byte ") + hex + " is not valid UTF-8: a URDF file is UTF-8 text");
      throw ConfigError(msg);
    }
    if (c == '\n') {
      ++line;
      line_start = i + 1;
    }
    i += len;
  }
}

class Validator {
 public:
  explicit Validator(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const TiXmlNode* node, const std::string& what) const {
    std::string where = source_;
    if (node != nullptr && node->Row() > 0) where += ":" + std::to_string(node->Row());
    throw ConfigError(where + ": " + what);
  }

  // Reads an attribute of n finite numbers; `context` names the element for messages.
  std::vector<double> numbers(const TiXmlElement* e, const char* attr, std::size_t n,
                              const std::string& context) const {
    const char* raw = e->Attribute(attr);
    if (raw == nullptr) return {};
    const std::vector<std::string> toks = splitWhitespace(raw);
    if (toks.size() != n)
      fail(e, context + ": attribute " + attr + "=\"" + raw + "\" must hold " + std::to_string(n) +
                  " number" + (n == 1 ? "" : "s") + ", found " + std::to_string(toks.size()));
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Parsed p = parseDouble(toks[i], v[i]);
      if (p == Parsed::OutOfRange)
        fail(e, context + ": attribute " + attr + ": '" + toks[i] + "' is out of range (a double holds magnitudes up to 1.8e308)");
      if (p == Parsed::NotANumber)
        fail(e, context + ": attribute " + attr + ": '" + toks[i] + "' is not a number");
      if (!std::isfinite(v[i]))
        fail(e, context + ": attribute " + attr + ": '" + toks[i] + "' is not finite");
    }
    return v;
  }

 private:
  std::string source_;
};

// A <joint> as written, with its elements (for their lines) and its <mimic>, if any.
struct JointRecord {
  const TiXmlElement* element = nullptr;
  std::string name, type, parent, child;
  const TiXmlElement* axis = nullptr;
  const TiXmlElement* limit = nullptr;
  const TiXmlElement* mimic = nullptr;
  std::string master;  ///< <mimic joint="...">
  double multiplier = 1.0, offset = 0.0;
  bool moving() const { return type == "revolute" || type == "continuous" || type == "prismatic"; }
};
using JointRecords = std::map<std::string, JointRecord>;

// urdfdom reports its parse errors through console_bridge; capture them for our message.
class CapturingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

std::mutex urdfdom_mutex;  // console_bridge's handler is process-global

// Validates the document structurally, with line numbers, before urdfdom sees it: what makes
// the file unreadable or not a tree, wherever it is. What only matters on the chosen chain
// (joint types, axes, limits, mimics) is checked there (checkChain).
JointRecords validate(const TiXmlDocument& doc, const std::string& source) {
  Validator v(source);
  const TiXmlElement* robot = doc.RootElement();
  if (robot == nullptr) v.fail(nullptr, "no XML element found");
  if (std::string(robot->Value()) != "robot")
    v.fail(robot, "root element is <" + std::string(robot->Value()) + ">, expected <robot>");
  if (robot->Attribute("name") == nullptr) v.fail(robot, "<robot> has no name attribute");

  std::map<std::string, const TiXmlElement*> links;
  for (const TiXmlElement* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
    const char* name = l->Attribute("name");
    if (name == nullptr) v.fail(l, "<link> has no name attribute");
    if (!links.emplace(name, l).second) v.fail(l, "link '" + std::string(name) + "' is defined twice");
  }
  if (links.empty()) v.fail(robot, "<robot> has no <link>");

  JointRecords joints;
  std::vector<const JointRecord*> order;
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    JointRecord r;
    r.element = j;
    const char* name = j->Attribute("name");
    if (name == nullptr) v.fail(j, "<joint> has no name attribute");
    r.name = name;
    const std::string ctx = "joint '" + r.name + "'";
    if (joints.count(r.name)) v.fail(j, ctx + " is defined twice");
    const char* type = j->Attribute("type");
    if (type == nullptr) v.fail(j, ctx + " has no type attribute");
    r.type = type;
    if (!r.moving() && r.type != "fixed" && r.type != "floating" && r.type != "planar")
      v.fail(j, ctx + ": unknown joint type '" + r.type +
                    "' (expected revolute, continuous, prismatic, fixed, floating or planar)");
    const TiXmlElement* parent = j->FirstChildElement("parent");
    if (parent == nullptr || parent->Attribute("link") == nullptr)
      v.fail(j, ctx + " has no <parent link=\"...\"/>");
    const TiXmlElement* child = j->FirstChildElement("child");
    if (child == nullptr || child->Attribute("link") == nullptr)
      v.fail(j, ctx + " has no <child link=\"...\"/>");
    r.parent = parent->Attribute("link");
    r.child = child->Attribute("link");
    if (!links.count(r.parent)) v.fail(parent, ctx + ": parent link '" + r.parent + "' is not defined");
    if (!links.count(r.child)) v.fail(child, ctx + ": child link '" + r.child + "' is not defined");
    if (const TiXmlElement* o = j->FirstChildElement("origin")) {
      v.numbers(o, "xyz", 3, ctx + " <origin>");
      v.numbers(o, "rpy", 3, ctx + " <origin>");
    }
    if ((r.axis = j->FirstChildElement("axis"))) v.numbers(r.axis, "xyz", 3, ctx + " <axis>");
    if ((r.limit = j->FirstChildElement("limit"))) {
      for (const char* a : {"lower", "upper", "velocity", "effort"}) v.numbers(r.limit, a, 1, ctx + " <limit>");
    } else if (r.type == "revolute" || r.type == "prismatic") {  // urdfdom refuses the file too
      v.fail(j, ctx + ": a " + r.type + " joint needs a <limit> element (URDF requires it)");
    }
    if ((r.mimic = j->FirstChildElement("mimic"))) {
      const char* master = r.mimic->Attribute("joint");
      if (master == nullptr) v.fail(r.mimic, ctx + " <mimic> has no joint attribute (the joint it follows)");
      r.master = master;
      if (const auto m = v.numbers(r.mimic, "multiplier", 1, ctx + " <mimic>"); !m.empty()) r.multiplier = m[0];
      if (const auto o = v.numbers(r.mimic, "offset", 1, ctx + " <mimic>"); !o.empty()) r.offset = o[0];
    }
    const auto it = joints.emplace(r.name, r).first;
    order.push_back(&it->second);
  }

  // Tree structure: every link has at most one parent joint, and no cycles.
  std::map<std::string, const JointRecord*> parent_of;
  for (const JointRecord* r : order) {
    auto [it, fresh] = parent_of.emplace(r->child, r);
    if (!fresh)
      v.fail(r->element, "link '" + r->child + "' is the child of both joint '" + it->second->name + "' and joint '" +
                             r->name + "': a kinematic loop (URDF describes trees)");
  }
  for (const auto& [link, _] : links) {
    std::set<std::string> seen{link};
    std::string cur = link;
    while (parent_of.count(cur)) {
      const JointRecord* j = parent_of.at(cur);
      cur = j->parent;
      if (!seen.insert(cur).second)
        v.fail(j->element, "joint '" + j->name + "' closes a kinematic loop through link '" + cur + "'");
    }
  }
  std::vector<std::string> roots;
  for (const auto& [link, _] : links)
    if (!parent_of.count(link)) roots.push_back(link);
  if (roots.size() != 1) {
    std::string list;
    for (const auto& r : roots) list += (list.empty() ? "" : ", ") + r;
    v.fail(robot, "the links form " + std::to_string(roots.size()) + " trees, expected one (roots: " + list + ")");
  }
  return joints;
}

Pose toPose(const urdf::Pose& p) {
  Pose X;
  X.p = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  X.R = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  return X;
}

// --- the chosen chain ----------------------------------------------------------------------

std::string num(double v) {
  char b[32];
  const auto r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

// A chain joint's coupling to its master (master < 0: an independent joint coordinate).
struct Coupling {
  int master = -1;
  double multiplier = 1.0, offset = 0.0;
  std::string master_name;
};
struct ChainJoints {
  std::vector<Coupling> coupling;  // per joint of the chain, base to tip
};

// What the chain needs of its joints: 1-DOF or fixed joints, a direction for each axis, limits
// in order, and each mimic following a joint coordinate of the chain (through other mimics,
// composed: q = a1 (a2 q_m + b2) + b1). Errors name the file, the line and the element.
ChainJoints checkChain(const std::vector<const JointRecord*>& on_chain, const JointRecords& records, const Validator& v,
                       const std::string& span) {
  std::map<std::string, int> coordinate;  // the independent joint coordinates, base to tip
  for (const JointRecord* r : on_chain) {
    const std::string ctx = "joint '" + r->name + "'";
    if (r->type == "floating" || r->type == "planar")
      v.fail(r->element, ctx + " is " + r->type + " and lies on the chain " + span +
                             ": the chain's joints must be revolute, continuous, prismatic or fixed");
    if (!r->moving()) continue;
    if (r->axis != nullptr) {
      // urdfdom 3.0 makes an <axis> without xyz the zero vector (the URDF default is 1 0 0).
      const auto xyz = v.numbers(r->axis, "xyz", 3, ctx + " <axis>");
      if (xyz.empty()) v.fail(r->axis, ctx + " <axis> has no xyz attribute");
      if (std::hypot(xyz[0], xyz[1], xyz[2]) < 1e-12) v.fail(r->axis, ctx + " <axis>: the axis is zero");
    }
    if (r->limit != nullptr && r->type != "continuous") {
      const auto lo = v.numbers(r->limit, "lower", 1, ctx + " <limit>");
      const auto hi = v.numbers(r->limit, "upper", 1, ctx + " <limit>");
      if (!lo.empty() && !hi.empty() && lo[0] > hi[0])
        v.fail(r->limit, ctx + " <limit>: lower " + std::to_string(lo[0]) + " is above upper " + std::to_string(hi[0]));
    }
    if (r->mimic == nullptr) coordinate.emplace(r->name, static_cast<int>(coordinate.size()));
  }
  ChainJoints out;
  for (const JointRecord* r : on_chain) {
    Coupling c;
    if (r->moving() && r->mimic != nullptr) {
      const std::string ctx = "joint '" + r->name + "' <mimic>";
      std::vector<std::string> trail{r->name};
      const JointRecord* cur = r;
      while (cur->mimic != nullptr) {
        const auto it = records.find(cur->master);
        if (it == records.end())
          v.fail(cur->mimic, "joint '" + cur->name + "' <mimic>: the joint it follows, '" + cur->master + "', is not defined");
        c.offset += c.multiplier * cur->offset;
        c.multiplier *= cur->multiplier;
        cur = &it->second;
        if (std::find(trail.begin(), trail.end(), cur->name) != trail.end()) {
          std::string cycle;
          for (const auto& t : trail) cycle += t + " -> ";
          v.fail(r->mimic, ctx + ": the mimic joints form a cycle (" + cycle + cur->name + ")");
        }
        trail.push_back(cur->name);
      }
      std::string via;
      for (std::size_t i = 1; i + 1 < trail.size(); ++i) via += (via.empty() ? " (through " : ", ") + trail[i];
      if (!via.empty()) via += ")";
      if (!cur->moving())
        v.fail(r->mimic, ctx + ": it follows joint '" + cur->name + "'" + via + ", a " + cur->type +
                             " joint: a mimic follows a revolute, continuous or prismatic joint");
      const auto m = coordinate.find(cur->name);
      if (m == coordinate.end())
        v.fail(r->mimic, ctx + ": it follows joint '" + cur->name + "'" + via + ", which is not on the chain " + span +
                             ": a mimic joint on the chain must follow a joint of the chain");
      c.master = m->second;
      c.master_name = cur->name;
    }
    out.coupling.push_back(c);
  }
  return out;
}

JointLimits limitsOf(const urdf::Joint& j) {
  JointLimits l;
  if (!j.limits) return l;
  if (j.type != urdf::Joint::CONTINUOUS) {
    l.lower = j.limits->lower;
    l.upper = j.limits->upper;
    l.bounded = true;
  }
  if (j.limits->velocity > 0) l.velocity = j.limits->velocity;  // 0 (common in real files): no limit given
  return l;
}

// A mimic q = a q_m + b within [lo, hi] with speed <= v bounds its master: q_m within
// [(lo - b)/a, (hi - b)/a] (ends swapped for a < 0) and |qdot_m| <= v/|a|, intersected with
// the master's own. With a = 0 the mimic is constant: b must lie within [lo, hi].
void foldMimicLimits(const JointRecord& r, const urdf::Joint& j, const Coupling& c, RobotJoint& master,
                     const Validator& v) {
  const JointLimits mine = limitsOf(j);
  const std::string ctx = "joint '" + r.name + "' <mimic>";
  const double a = c.multiplier, b = c.offset;
  if (mine.bounded && a == 0.0 && (b < mine.lower || b > mine.upper))
    v.fail(r.mimic, ctx + ": with multiplier 0 it stays at " + num(b) + ", outside its limits [" + num(mine.lower) + ", " +
                        num(mine.upper) + "]");
  if (a == 0.0) return;
  if (mine.bounded) {
    double lo = (mine.lower - b) / a, hi = (mine.upper - b) / a;
    if (a < 0) std::swap(lo, hi);
    JointLimits& l = master.limits;
    const JointLimits before = l;
    l.lower = l.bounded ? std::max(l.lower, lo) : lo;
    l.upper = l.bounded ? std::min(l.upper, hi) : hi;
    l.bounded = true;
    if (l.lower > l.upper)
      v.fail(r.mimic, ctx + ": its limits [" + num(mine.lower) + ", " + num(mine.upper) + "] need joint '" + master.name +
                          "' within [" + num(lo) + ", " + num(hi) + "], outside its own limits [" +
                          num(before.lower) + ", " + num(before.upper) + "]");
  }
  if (hasVelocityLimit(mine)) master.limits.velocity = std::min(master.limits.velocity, mine.velocity / std::abs(a));
}

}  // namespace

Robot parseUrdf(const std::string& xml, const std::string& source, const std::string& base_link_in,
                const std::string& tip_link_in) {
  if (xml.find_first_not_of(" \t\r\n") == std::string::npos) throw ConfigError(source + ": the file is empty");
  checkUtf8Text(xml, source);
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) {
    throw ConfigError(source + ":" + std::to_string(doc.ErrorRow()) + ":" + std::to_string(doc.ErrorCol()) +
                      ": malformed XML: " + doc.ErrorDesc());
  }
  const JointRecords records = validate(doc, source);

  urdf::ModelInterfaceSharedPtr model;
  {
    std::lock_guard<std::mutex> lock(urdfdom_mutex);
    CapturingHandler handler;
    console_bridge::useOutputHandler(&handler);
    model = urdf::parseURDF(xml);
    console_bridge::restorePreviousOutputHandler();
    if (!model) throw ConfigError(source + ": urdfdom rejected the model: " + handler.messages);
  }

  const std::string base_link = base_link_in.empty() ? model->getRoot()->name : base_link_in;
  std::string tip_link = tip_link_in;
  if (tip_link.empty()) {
    std::vector<std::string> leaves;
    for (const auto& [name, link] : model->links_)
      if (link->child_joints.empty()) leaves.push_back(name);
    if (leaves.size() != 1) {
      std::string list;
      for (const auto& l : leaves) list += (list.empty() ? "" : ", ") + l;
      throw ConfigError(source + ": the robot has several leaf links (" + list + "): choose the tip link");
    }
    tip_link = leaves.front();
  }
  if (!model->getLink(base_link)) throw ConfigError(source + ": base link '" + base_link + "' is not defined");
  if (!model->getLink(tip_link)) throw ConfigError(source + ": tip link '" + tip_link + "' is not defined");

  // Walk from the tip up to the base.
  std::vector<urdf::JointConstSharedPtr> path;
  for (urdf::LinkConstSharedPtr l = model->getLink(tip_link); l->name != base_link;) {
    if (!l->parent_joint)
      throw ConfigError(source + ": base link '" + base_link + "' is not an ancestor of tip link '" + tip_link + "'");
    path.push_back(l->parent_joint);
    l = model->getLink(l->parent_joint->parent_link_name);
  }

  std::vector<const JointRecord*> on_chain;  // base to tip
  for (auto it = path.rbegin(); it != path.rend(); ++it) on_chain.push_back(&records.at((*it)->name));
  const ChainJoints cj = checkChain(on_chain, records, Validator(source), "from '" + base_link + "' to '" + tip_link + "'");

  PrimitiveChain chain;
  std::vector<std::string> seg_joint, seg_link;
  std::vector<RobotJoint> joints;
  std::vector<JointCoupling> couplings;
  for (std::size_t k = 0; k < on_chain.size(); ++k) {
    const JointRecord& r = *on_chain[k];
    const urdf::Joint& j = *path[path.size() - 1 - k];
    const Pose X = toPose(j.parent_to_joint_origin_transform);
    const Eigen::Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
    if (j.type == urdf::Joint::FIXED) {
      chain.addFixed(X);
    } else {
      if (!axis.allFinite() || axis.norm() < 1e-12)  // e.g. what urdfdom made of an odd <axis>
        throw ConfigError(source + ": joint '" + j.name + "': the axis (" + std::to_string(axis.x()) + ", " +
                          std::to_string(axis.y()) + ", " + std::to_string(axis.z()) + ") is not a direction");
      const MotionType type = j.type == urdf::Joint::PRISMATIC ? MotionType::Prismatic : MotionType::Revolute;
      const Coupling& c = cj.coupling[k];
      if (c.master < 0) {
        RobotJoint rj;
        rj.name = j.name;
        rj.type = type;
        rj.limits = limitsOf(j);
        rj.source = source + ":" + std::to_string(r.element->Row());
        chain.addMotion(X, type, axis, static_cast<int>(joints.size()));
        joints.push_back(rj);
      } else {
        chain.addCoupledMotion(X, type, axis, c.master, c.multiplier, c.offset);
        couplings.push_back({j.name, c.master, c.multiplier, c.offset});
      }
    }
    seg_joint.push_back(j.name);
    seg_link.push_back(j.child_link_name);
  }
  // A mimic's limits bound its master (urdf_loader.hpp), checked once every master exists.
  for (std::size_t k = 0; k < on_chain.size(); ++k)
    if (cj.coupling[k].master >= 0)
      foldMimicLimits(*on_chain[k], *path[path.size() - 1 - k], cj.coupling[k],
                      joints[static_cast<std::size_t>(cj.coupling[k].master)], Validator(source));
  return Robot(model->getName(), base_link, std::move(chain), std::move(seg_joint), std::move(seg_link),
               std::move(joints), std::move(couplings));
}

Robot loadUrdf(const std::string& path, const std::string& base_link, const std::string& tip_link) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();
  return parseUrdf(text.str(), path, base_link, tip_link);
}

}  // namespace itasc
