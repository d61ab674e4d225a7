#include "itasc/kinematics/urdf_loader.hpp"

// The robot from a URDF file: the document's checks (urdf_document.hpp), urdfdom's parse, and
// the chosen chain: its joints' types, axes and limits, the mimic couplings and their limits.
#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include "itasc/error.hpp"
#include "itasc/number_text.hpp"
#include "urdf_document.hpp"

namespace itasc {

using urdf_detail::JointRecord;
using urdf_detail::JointRecords;
using urdf_detail::Validator;

namespace {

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

Pose toPose(const urdf::Pose& p) {
  Pose X;
  X.p = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  X.R = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  return X;
}

// --- the chosen chain ----------------------------------------------------------------------

// What the chain needs of its joints: 1-DOF or fixed joints, a direction for each axis, limits
// in order, and each mimic following a joint coordinate of the chain (through other mimics,
// composed: q = a1 (a2 q_m + b2) + b1). Returns each chain joint's coupling, base to tip
// (master -1: an independent joint coordinate). Errors name the file, the line and the element.
std::vector<JointCoupling> checkChain(const std::vector<const JointRecord*>& on_chain, const JointRecords& records, const Validator& v,
                       const std::string& span) {
  std::map<std::string, int> coordinate;  // the independent joint coordinates, base to tip
  for (const JointRecord* r : on_chain) {
    const std::string ctx = "joint '" + r->name + "'";
    if (r->type == "floating" || r->type == "planar")
      v.fail(r->element, ctx + " is " + r->type + " and lies on the chain " + span +
                             ": the chain's joints must be revolute, continuous, prismatic or fixed (choose a base link below it)");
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
  std::vector<JointCoupling> out;
  for (const JointRecord* r : on_chain) {
    JointCoupling c;
    c.joint = r->name;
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
    }
    out.push_back(c);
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
void foldMimicLimits(const JointRecord& r, const urdf::Joint& j, const JointCoupling& c, RobotJoint& master,
                     const Validator& v) {
  const JointLimits mine = limitsOf(j);
  const std::string ctx = "joint '" + r.name + "' <mimic>";
  const double a = c.multiplier, b = c.offset;
  if (mine.bounded && a == 0.0 && (b < mine.lower || b > mine.upper))
    v.fail(r.mimic, ctx + ": with multiplier 0 it stays at " + shortestNumber(b) + ", outside its limits [" + shortestNumber(mine.lower) + ", " +
                        shortestNumber(mine.upper) + "]");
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
      v.fail(r.mimic, ctx + ": its limits [" + shortestNumber(mine.lower) + ", " + shortestNumber(mine.upper) + "] need joint '" + master.name +
                          "' within [" + shortestNumber(lo) + ", " + shortestNumber(hi) + "], outside its own limits [" +
                          shortestNumber(before.lower) + ", " + shortestNumber(before.upper) + "]");
  }
  if (hasVelocityLimit(mine)) master.limits.velocity = std::min(master.limits.velocity, mine.velocity / std::abs(a));
}

}  // namespace

Robot parseUrdf(const std::string& xml, const std::string& source, const std::string& base_link_in,
                const std::string& tip_link_in) {
  if (xml.find_first_not_of(" \t\r\n") == std::string::npos) throw ConfigError(source + ": the file is empty");
  urdf_detail::checkUtf8Text(xml, source);
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) {  // TinyXML's row is 1-based; 0 where it has no place (no element at all)
    std::string what = source;
    if (doc.ErrorRow() > 0) {
      what += ':';
      what += std::to_string(doc.ErrorRow());
      what += ':';
      what += std::to_string(doc.ErrorCol());
    }
    what += ": malformed XML: ";
    what += doc.ErrorDesc();
    if (doc.ErrorRow() <= 0) what += " (no XML element: a URDF is an XML file with a <robot> element)";
    throw ConfigError(what);
  }
  const JointRecords records = urdf_detail::validate(doc, source);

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
  const std::vector<JointCoupling> coupling = checkChain(on_chain, records, Validator(source), "from '" + base_link + "' to '" + tip_link + "'");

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
      const JointCoupling& c = coupling[k];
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
        couplings.push_back(c);
      }
    }
    seg_joint.push_back(j.name);
    seg_link.push_back(j.child_link_name);
  }
  // A mimic's limits bound its master (urdf_loader.hpp), checked once every master exists.
  for (std::size_t k = 0; k < on_chain.size(); ++k)
    if (coupling[k].master >= 0)
      foldMimicLimits(*on_chain[k], *path[path.size() - 1 - k], coupling[k],
                      joints[static_cast<std::size_t>(coupling[k].master)], Validator(source));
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
