// itasc: the command-line tool.
//
//   itasc                         the main job: run the laser tracing demo and plot it
//   itasc describe [URDF]         a robot: joints, limits, tip pose and Jacobian at q = 0
//   itasc check TASK.yaml         validate a task file and print the effective configuration
//   itasc run TASK.yaml --out DIR simulate; write DIR/log.csv and DIR/summary.json
//   itasc plot DIR                figures of a run (PNG) into DIR
//   itasc view DIR                DIR/view.html: the browser 3-D replay of a run (offline, one file)
//   itasc batch TASK.yaml ...     Monte-Carlo runs of a task
//   itasc study TASK.yaml ...     estimators x prior scales, paired by seed (study.cpp)
//
// Exit codes: 0 success, 1 bad command line, 2 bad input (file, key, value), 3 other failure,
// 4 (itasc run) the task was not served: the robot held in more than 10% of the cycles (a
// warning names the features and time spans; --allow-failures keeps 0).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>

#include "commands.hpp"
#include "itasc/error.hpp"

namespace {
// CLI11 reads "-3" into an unsigned seed as 2^64 - 3; refuse it with a plain message.
const CLI::Validator kNonNegative(
    [](std::string& v) { return !v.empty() && v[0] == '-' ? "must not be negative, got " + v : std::string(); },
    "NONNEGATIVE");
// A count (--runs, --jobs): an integer of at least 1, said plainly (CLI::PositiveNumber's message
// prints the range up to DBL_MAX in 300 digits).
const CLI::Validator kAtLeastOne(
    [](std::string& v) {
      try {
        std::size_t used = 0;
        const long n = std::stol(v, &used);
        if (used == v.size() && n >= 1 && n <= std::numeric_limits<int>::max()) return std::string();
      } catch (const std::exception&) {
      }
      return "must be an integer from 1 to " + std::to_string(std::numeric_limits<int>::max()) + ", got " + v;
    },
    "INT>=1");
}  // namespace

int main(int argc, char** argv) {
  using namespace itasc::cli;
  CLI::App app{"itasc: constraint-based robot task specification with estimation of geometric uncertainty"};
  app.require_subcommand(0, 1);

  DescribeArgs da;
  da.urdf = dataDir() + "/models/puma560.urdf";
  CLI::App* describe = app.add_subcommand("describe", "describe a robot model: joints, limits, tip pose and Jacobian");
  describe->add_option("urdf", da.urdf, "URDF file (default: the shipped PUMA 560, models/puma560.urdf)");
  describe->add_option("--base", da.base, "base link (default: the root link)");
  describe->add_option("--tip", da.tip, "tip link (default: the only leaf link)");

  std::string check_task;
  CLI::App* check = app.add_subcommand("check", "validate a task file and print the effective configuration");
  check->add_option("task", check_task, "task file (YAML)")->required();

  RunArgs ra;
  CLI::App* run = app.add_subcommand("run", "simulate a task; write DIR/log.csv and DIR/summary.json");
  run->add_option("task", ra.task, "task file (YAML)")->required();
  run->add_option("--out", ra.out, "output directory")->required();
  run->add_option("--seed", ra.seed, "seed of every noise source (overrides simulation.seed)")->check(kNonNegative);
  run->add_option("--dt", ra.dt, "time step in s (overrides simulation.dt)");
  run->add_option("--duration", ra.duration, "simulated time in s (overrides simulation.duration)");
  run->add_option("--log-rate", ra.log_rate,
                  "rows of log.csv per simulated second (overrides simulation.log_rate; default: every cycle); "
                  "the summary still covers every cycle");
  run->add_flag("--plot", ra.plot, "also write the figures (itasc plot)");
  CLI::Option* view_flag = run->add_flag("--view", ra.view, "also write DIR/view.html, the browser replay (itasc view)");
  run->add_flag("--no-view-data", ra.no_view_data,
                "do not write view_frames.csv and view_scene.json, the data of itasc view (about 17 MB per simulated "
                "minute at 60 Hz)")
      ->excludes(view_flag);
  run->add_flag("--quiet", ra.quiet, "print nothing but errors");
  run->add_flag("--allow-failures", ra.allow_failures,
                "exit 0 even when the task was not served (the robot held in more than 10% of the cycles)");
  run->add_flag("--draw-initial-estimate", ra.draw_initial,
                "start the estimator from an estimate drawn from the prior around the truth (as itasc batch does)");

  std::string plot_dir;
  CLI::App* plot = app.add_subcommand("plot", "write PNG figures of a run into its directory");
  plot->add_option("dir", plot_dir, "directory of a run (log.csv, summary.json)")->required();

  std::string view_dir;
  CLI::App* view = app.add_subcommand("view", "write DIR/view.html: a 3-D replay of a run that opens offline in a browser");
  view->add_option("dir", view_dir, "directory of a run (log.csv, view_frames.csv, view_scene.json)")->required();

  BatchArgs ba;
  CLI::App* batch = app.add_subcommand("batch", "Monte-Carlo runs of a task: JSON Lines per run and an aggregate");
  batch->add_option("task", ba.task, "task file (YAML)")->required();
  batch->add_option("--runs", ba.runs, "number of runs")->required()->check(kAtLeastOne);
  batch->add_option("--seed", ba.seed, "first seed; run i uses seed + i")->check(kNonNegative);
  batch->add_option("--out", ba.out, "output directory")->required();
  batch->add_option("--jobs", ba.jobs, "parallel jobs, at least 1 (default: all cores)")->check(kAtLeastOne);
  batch->add_option("--duration", ba.duration, "simulated time in s (overrides simulation.duration)");
  batch->add_option("--prior-scale", ba.prior_scale,
                    "multiply the prior sigma of every estimated coordinate by this factor before drawing the initial "
                    "estimates (default 1)");

  StudyArgs sa;
  CLI::App* study = app.add_subcommand(
      "study", "estimators against prior scales, paired by seed: DIR/study.json, study.csv and a figure");
  study->add_option("task", sa.task, "task file (YAML)")->required();
  study->add_option("--estimators", sa.estimators,
                    "comma-separated configurations replacing estimator.type: ekf, ukf, particle, multi_hypothesis, smoother, "
                    "or a hand-over FIRST+SECOND (particle+ekf, multi_hypothesis+ekf, multi_hypothesis+smoother)")
      ->required();
  study->add_option("--prior-scale", sa.prior_scales, "comma-separated prior scales K, e.g. 1,2,3,5")->required();
  study->add_option("--runs", sa.runs, "runs per cell (seeds seed .. seed + runs - 1)")->check(kAtLeastOne);
  study->add_option("--seed", sa.seed, "first seed (default 1); run i uses seed + i in every cell")->check(kNonNegative);
  study->add_option("--seed-range", sa.seed_range, "A:B: seeds A..B inclusive, instead of --seed and --runs (to split a study)");
  study->add_option("--out", sa.out, "output directory")->required();
  study->add_option("--jobs", sa.jobs, "parallel jobs, at least 1 (default: all cores)")->check(kAtLeastOne);
  study->add_option("--duration", sa.duration, "simulated time in s (overrides simulation.duration)");
  study->add_option("--geometry", sa.geometry, "file (the task's geometry) or random (a geometry drawn per seed)")
      ->check(CLI::IsMember({"file", "random"}));
  study->add_flag("--no-plot", sa.no_plot, "do not write the figure");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 1;  // --help is not an error; any other parse error exits 1
  }
  try {
    if (*describe) return runDescribe(da);
    if (*check) return runCheck(check_task);
    if (*run) return runRun(ra);
    if (*plot) return runPlot(plot_dir);
    if (*view) return runView(view_dir);
    if (*batch) return runBatch(ba);
    if (*study) return runStudy(sa);
    return runDemo();
  } catch (const itasc::ConfigError& e) {
    std::fprintf(stderr, "itasc: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "itasc: error: %s\n", e.what());
    return 3;
  }
}
