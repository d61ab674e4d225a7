#pragma once
// The effective configuration of a task, every default made explicit (`itasc check`), and a
// robot model (`itasc describe`). Numbers that identify a model (poses, couplings, limits in
// describeRobot) are printed in the shortest form that reads back to the same double; a
// limit that is not given prints as "none".

#include <string>

#include "itasc/io/task_file.hpp"
#include "itasc/number_text.hpp"  // shortestNumber

namespace itasc {

std::string describeTask(const TaskFile& tf);

/// Joints (type, limits, velocity limits), mimic couplings, warnings, and the tip's pose and
/// Jacobian at q = 0.
std::string describeRobot(const Robot& robot);

}  // namespace itasc
