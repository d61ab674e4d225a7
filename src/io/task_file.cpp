#include "itasc/io/task_file.hpp"

// The task file: YAML in, a validated Task out (docs/task-file.md). The YAML node helper is in
// yaml_node.hpp, one parser per section in task_file_model.cpp and task_file_options.cpp; the
// assembled task is checked by validateTask.
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "task_file_sections.hpp"

namespace itasc {

using detail::Node;

TaskFile parseTaskFileUnchecked(const std::string& text, const std::string& source, const std::string& base_dir);
TaskFile parseTaskFileRoot(const YAML::Node& root, const std::string& source, const std::string& base_dir);

namespace {
std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}
std::string baseDir(const std::string& path) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return dir.empty() ? "." : dir;
}
}  // namespace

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
  return parseTaskFileRoot(root, source, base_dir);
}

TaskFile parseTaskFileRoot(const YAML::Node& root, const std::string& source, const std::string& base_dir) {
  const Node top(root, "", &source);
  if (!root.IsMap()) top.fail("a task file is a map with keys robot, objects, features, constraints, ...");
  top.allowKeys({"name", "robot", "uncertainty", "fading", "objects", "features", "constraints", "measurements",
                 "solver", "consistency", "estimator", "runtime", "simulation"});
  TaskFile tf;
  tf.path = source;
  Task& task = tf.task;
  task.name = top.getString("name", std::filesystem::path(source).stem().string());
  parseRobot(top.required("robot"), base_dir, task);
  {  // the URDF's path, as parseRobot resolved it (for the view data)
    std::filesystem::path p = top.required("robot").required("urdf").toString();
    if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
    tf.urdf = p.lexically_normal().string();
  }
  if (top.has("uncertainty")) parseUncertainty(top["uncertainty"], task);
  if (top.has("fading")) parseFading(top["fading"], task);
  parseObjects(top.required("objects"), task);
  parseFeatures(top.required("features"), task);
  parseConstraints(top.required("constraints"), task);
  if (top.has("measurements")) parseMeasurements(top["measurements"], task);

  if (top.has("solver")) parseSolver(top["solver"], task.solver);
  if (top.has("consistency")) parseConsistency(top["consistency"], task.consistency);
  if (top.has("estimator")) parseEstimator(top["estimator"], task);
  if (top.has("runtime")) parseRuntime(top["runtime"], task, task.runtime);
  if (top.has("simulation")) parseSimulation(top["simulation"], task, tf.simulation);
  // The assembled task's rules (taskProblem, the one place each is written), at their line.
  if (const auto p = taskProblem(task)) top.find(p->path).fail(p->what);
  return tf;
}

TaskFile loadTaskFile(const std::string& path) { return parseTaskFile(readFile(path), path, baseDir(path)); }

TaskFile loadTaskFileWithEstimator(const std::string& path, const std::string& config, const std::string& option) {
  const std::string what = option + " " + config + ": ";
  const auto plus = config.find('+');
  const std::string first = config.substr(0, plus);
  const std::string second = plus == std::string::npos ? std::string() : config.substr(plus + 1);
  if (first.empty() || (plus != std::string::npos && second.empty()))
    throw ConfigError(what + "an estimator type (ekf, ukf, particle, multi_hypothesis, smoother) or a hand-over FIRST+SECOND, "
                             "e.g. multi_hypothesis+ekf");
  if (second.find('+') != std::string::npos)
    throw ConfigError(what + "at most one hand-over (FIRST+SECOND, e.g. particle+ekf)");
  const std::string text = readFile(path);
  try {
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
    }
    if (root.IsMap()) {
      if (!root["estimator"] || root["estimator"].IsNull()) root["estimator"] = YAML::Node(YAML::NodeType::Map);
      YAML::Node e = root["estimator"];
      if (e.IsMap()) {
        e["type"] = first;
        if (second.empty()) {
          e.remove("hand_over");
        } else {
          if (!e["hand_over"] || !e["hand_over"].IsMap()) e["hand_over"] = YAML::Node(YAML::NodeType::Map);
          e["hand_over"]["to"] = second;
        }
      }
    }
    return parseTaskFileRoot(root, path, baseDir(path));
  } catch (const YAML::Exception& e) {
    throw ConfigError(what + path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  } catch (const ConfigError& e) {
    throw ConfigError(what + e.what());
  }
}

std::string simulationStepsError(double dt, double duration) {
  const double steps = duration / dt;
  const std::string what = " (duration " + Node::fmt(duration) + " s, dt " + Node::fmt(dt) + " s)";
  if (steps < 1) return "the run is shorter than one step" + what;
  if (steps > 1e8) return "more than 1e8 steps" + what;
  return {};
}

}  // namespace itasc
