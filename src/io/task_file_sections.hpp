#pragma once
// The task file's sections, one parser each (private to src/io/): each reads its section of the
// YAML into the task, checking with the file, line and key what only the file can say (unknown
// keys, types, ranges, names); validateTask checks the assembled task.

#include <string>

#include "itasc/io/task_file.hpp"
#include "yaml_node.hpp"

namespace itasc::detail {

void parseRobot(const Node& r, const std::string& base_dir, Task& task);
void parseUncertainty(const Node& list, Task& task);
void parseFading(const Node& fading, Task& task);
void parseObjects(const Node& map, Task& task);
void parseFeatures(const Node& map, Task& task);
void parseConstraints(const Node& list, Task& task);
void parseMeasurements(const Node& list, Task& task);
void parseSolver(const Node& s, SolverOptions& o);
void parseConsistency(const Node& c, ConsistencyOptions& o);
void parseEstimator(const Node& e, Task& task);
void parseRuntime(const Node& r, const Task& task, RuntimeOptions& o);
void parseSimulation(const Node& s, const Task& task, SimulationOptions& o);

}  // namespace itasc::detail
