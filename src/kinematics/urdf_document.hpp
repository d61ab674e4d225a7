#pragma once
// The URDF document as written (private to src/kinematics/): the text's checks before TinyXML
// sees it, strict locale-independent numbers, and the structural validation that names the
// file, line and element: what makes a file unreadable or not one tree, wherever it is. What
// matters only on the chosen chain is checked by the loader (urdf_loader.cpp).

#include <tinyxml.h>

#include <map>
#include <string>
#include <vector>

namespace itasc::urdf_detail {

/// Throws ConfigError naming the line and column of the first byte that is not well-formed
/// UTF-8 (or a NUL byte): TinyXML 2.6.2 reads past the buffer on such text.
void checkUtf8Text(const std::string& text, const std::string& source);

/// Messages "<source>:<line>: <what>", and attributes read as numbers.
class Validator {
 public:
  explicit Validator(std::string source) : source_(std::move(source)) {}
  [[noreturn]] void fail(const TiXmlNode* node, const std::string& what) const;
  /// Attribute `attr` of e as n finite numbers (empty if absent); `context` names the element.
  std::vector<double> numbers(const TiXmlElement* e, const char* attr, std::size_t n, const std::string& context) const;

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

/// Validates the document (root <robot>, links, joints, numbers, one tree) and returns its
/// joints by name. Throws ConfigError.
JointRecords validate(const TiXmlDocument& doc, const std::string& source);

}  // namespace itasc::urdf_detail
