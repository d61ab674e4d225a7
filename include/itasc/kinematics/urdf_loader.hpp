#pragma once
// Robot models from URDF (urdfdom), with validation that names the file, line and element.

#include <string>

#include "itasc/kinematics/robot.hpp"

namespace itasc {

/// Loads the serial chain from `base_link` to `tip_link` of the URDF file at `path`.
/// An empty `base_link` means the root link; an empty `tip_link` means the only leaf link
/// (an error if the tree has several: then the leaves are listed). `base_link` must be an
/// ancestor of `tip_link`. Any file urdfdom accepts that is one tree loads; only the chain's
/// joints must be revolute, continuous, prismatic or fixed (floating and planar joints off the
/// chain are fine), and only there are axes and limits checked (docs/task-file.md, "The URDF
/// file"). On the chain:
/// - a joint with velocity="0" (or <= 0, or no <limit>) has no velocity limit (kNoVelocityLimit;
///   Robot::warnings names it);
/// - a mimic joint (<mimic joint="m" multiplier="a" offset="b">) is no joint coordinate: it
///   follows its master, q = a q_m + b (Robot::couplings; a mimic of a mimic is composed), and its
///   limits are folded into the master's: q_m within [(lower - b)/a, (upper - b)/a] (swapped for
///   a < 0) and |qdot_m| <= velocity/|a|, intersected with the master's own. A master that is
///   missing, not a 1-DOF joint or off the chain, a cycle of mimics, and folded limits that leave
///   the master no range are errors.
/// Throws ConfigError ("<file>:<line>: <element>: <what is wrong>") on any bad input.
Robot loadUrdf(const std::string& path, const std::string& base_link = "",
               const std::string& tip_link = "");

/// The same from a string; `source` names it in error messages.
Robot parseUrdf(const std::string& xml, const std::string& source, const std::string& base_link = "",
                const std::string& tip_link = "");

}  // namespace itasc
