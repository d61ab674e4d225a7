#pragma once
// YAML task files: one schema, documented in docs/task-file.md.
// Paths are relative to the task file. Angles are in radians unless the key ends in _deg.

#include <string>

#include "itasc/sim/simulation_options.hpp"
#include "itasc/task/task.hpp"

namespace itasc {

struct TaskFile {
  std::string path;  ///< the task file
  std::string urdf;  ///< the robot's URDF file (robot.urdf, resolved against the task file's folder)
  Task task;
  SimulationOptions simulation;
};

/// The bounds of a simulated run, shared by the task file and the command line: empty if
/// dt and duration (both positive) give from 1 to 1e8 steps, else what is wrong.
std::string simulationStepsError(double dt, double duration);

/// Loads and validates a task file. Throws ConfigError "<file>:<line>: <key path>: <what>".
TaskFile loadTaskFile(const std::string& path);

/// Loads a task file with its estimator configuration replaced by `config`, as if the file said
/// so: an estimator type ("ekf", "ukf", "particle", "multi_hypothesis") sets estimator.type and
/// drops estimator.hand_over; a hand-over chain "FIRST+SECOND" sets estimator.type: FIRST and
/// estimator.hand_over.to: SECOND (its `after` as in the file, else 1 s). The other estimator
/// keys stay, and the result is validated exactly as the file would be with those keys (a key of
/// another type is refused, not dropped). Throws ConfigError "<option> <config>: <what>".
TaskFile loadTaskFileWithEstimator(const std::string& path, const std::string& config,
                                   const std::string& option = "--estimators");

/// The same from text; `source` names it in messages and `base_dir` resolves relative paths.
TaskFile parseTaskFile(const std::string& text, const std::string& source, const std::string& base_dir);

}  // namespace itasc
