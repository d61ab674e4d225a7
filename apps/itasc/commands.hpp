#pragma once
// The tool's subcommands.
#include <cstdint>
#include <optional>
#include <string>

namespace itasc::cli {

std::string dataDir();

struct DescribeArgs {
  std::string urdf, base, tip;
};
/// `itasc run`'s exit code when the task was not served: the robot held (a failed loop of a
/// required or on_loss: hold feature, a watchdog hold) in more than kNotServedFraction of the
/// cycles. --allow-failures keeps 0 for studies that expect it.
constexpr int kExitNotServed = 4;
constexpr double kNotServedFraction = 0.10;

struct RunArgs {
  std::string task, out;
  std::optional<std::uint64_t> seed;
  std::optional<double> dt, duration, log_rate;
  bool plot = false, quiet = false, draw_initial = false, view = false, allow_failures = false, no_view_data = false;
  bool plots_follow = false;  ///< the caller plots the run itself (the demo): its figures are not stale
};
struct BatchArgs {
  std::string task, out;
  int runs = 0;
  std::uint64_t seed = 1;
  int jobs = 0;
  std::optional<double> duration;
  double prior_scale = 1.0;
};

struct StudyArgs {
  std::string task, out;
  std::string estimators, prior_scales;  ///< comma-separated lists, as given
  std::optional<int> runs;
  std::optional<std::uint64_t> seed;
  std::string seed_range;  ///< "A:B": seeds A..B (as batch splits), instead of --seed and --runs
  int jobs = 0;
  std::optional<double> duration;
  std::string geometry = "file";  ///< "file" or "random"
  bool no_plot = false;
};

int runDescribe(const DescribeArgs& a);
int runCheck(const std::string& task);
int runRun(const RunArgs& a);
int runPlot(const std::string& dir);
/// DIR/view.html, the browser replay (view.cpp). Throws ConfigError for a missing or cut-short
/// log or view data, or a build without the viewer; then writes nothing.
int runView(const std::string& dir);
/// Throws ConfigError (what is missing and why) where this build has no viewer bundle.
void requireViewer();
int runBatch(const BatchArgs& a);
/// DIR/study.json, DIR/study.csv, DIR/runs/*.jsonl and the figure DIR/study_<task>.png (study.cpp).
/// Every option is checked, and every configuration loaded, before anything runs or DIR is touched.
int runStudy(const StudyArgs& a);
int runDemo();

}  // namespace itasc::cli
