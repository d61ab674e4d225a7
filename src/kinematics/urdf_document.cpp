#include "urdf_document.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include "itasc/error.hpp"

namespace itasc::urdf_detail {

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
}  // namespace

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

void Validator::fail(const TiXmlNode* node, const std::string& what) const {
  std::string where = source_;
  if (node != nullptr && node->Row() > 0) where += ":" + std::to_string(node->Row());
  throw ConfigError(where + ": " + what);
}

std::vector<double> Validator::numbers(const TiXmlElement* e, const char* attr, std::size_t n,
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
    // urdfdom reads no <axis> of a fixed or floating joint: neither do we.
    if (r.type != "fixed" && r.type != "floating" && (r.axis = j->FirstChildElement("axis")))
      v.numbers(r.axis, "xyz", 3, ctx + " <axis>");
    if ((r.limit = j->FirstChildElement("limit"))) {
      for (const char* a : {"lower", "upper", "velocity", "effort"}) v.numbers(r.limit, a, 1, ctx + " <limit>");
      for (const char* a : {"effort", "velocity"})  // urdfdom refuses the file without them
        if (r.limit->Attribute(a) == nullptr)
          v.fail(r.limit, ctx + " <limit> has no " + a + " attribute (URDF requires effort and velocity; velocity=\"0\" says none)");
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

}  // namespace itasc::urdf_detail
