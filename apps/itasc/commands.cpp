#include "commands.hpp"

#include <cctype>
#include <cmath>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <cstdlib>
#include <filesystem>
#include <initializer_list>
#include <iostream>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>

#include "itasc/error.hpp"
#include "itasc/io/batch.hpp"
#include "itasc/io/run_log.hpp"
#include "itasc/io/task_describe.hpp"
#include "itasc/io/task_file.hpp"
#include "itasc/io/view_log.hpp"
#include "itasc/kinematics/urdf_loader.hpp"

namespace itasc::cli {

std::string dataDir() {
  if (const char* env = std::getenv("ITASC_DATA_DIR")) return env;
  if (std::filesystem::exists(ITASC_SOURCE_DIR "/models")) return ITASC_SOURCE_DIR;
  return ITASC_INSTALL_DATADIR;
}

namespace {
// A file given to the other command (by its extension): the loader's error, and which command
// reads it.
bool hasExtension(const std::string& path, std::initializer_list<const char*> exts) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* x : exts)
    if (e == x) return true;
  return false;
}
}  // namespace

int runDescribe(const DescribeArgs& a) {
  try {
    std::cout << describeRobot(loadUrdf(a.urdf, a.base, a.tip));
  } catch (const ConfigError&) {
    std::error_code ec;  // a task file that exists, given in place of a URDF: say so instead
    if (!hasExtension(a.urdf, {".yaml", ".yml"}) || !std::filesystem::is_regular_file(a.urdf, ec)) throw;
    throw ConfigError(a.urdf + ": a task file (YAML), not a URDF: itasc describe reads a URDF; for a task file use itasc check " +
                      a.urdf);
  }
  return 0;
}

namespace {
// Building the simulator builds the controller (every loop closed at q0, the estimator) and
// the sensors: errors there are configuration errors of the file too, and are named so.
std::unique_ptr<Simulator> buildSimulator(const TaskFile& tf) {
  try {
    return std::make_unique<Simulator>(tf.task, tf.simulation);
  } catch (const ConfigError& e) {
    throw ConfigError(tf.path + ": " + e.what());
  }
}
}  // namespace

int runCheck(const std::string& task) {
  const TaskFile tf = [&] {
    try {
      return loadTaskFile(task);
    } catch (const ConfigError&) {
      std::error_code ec;  // a URDF that exists, given in place of a task file: say so instead
      if (!hasExtension(task, {".urdf", ".xml"}) || !std::filesystem::is_regular_file(task, ec)) throw;
      throw ConfigError(task + ": a URDF (XML), not a task file: itasc check reads a task file; for a URDF use itasc describe " +
                        task);
    }
  }();
  (void)buildSimulator(tf);
  std::cout << describeTask(tf) << "ok: " << task << " is valid\n";
  return 0;
}

namespace {
TaskFile loadWithOverrides(const std::string& task, const std::optional<std::uint64_t>& seed,
                           const std::optional<double>& dt, const std::optional<double>& duration) {
  TaskFile tf = loadTaskFile(task);
  auto g = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return std::string(buf);
  };
  auto seconds = [&](const char* option, double v) {
    if (!(std::isfinite(v) && v > 0))
      throw ConfigError(std::string(option) + " " + g(v) + ": must be a positive, finite number of seconds");
    return v;
  };
  if (seed) tf.simulation.seed = *seed;
  if (dt) tf.simulation.dt = seconds("--dt", *dt);
  if (duration) tf.simulation.duration = seconds("--duration", *duration);
  if (dt || duration)  // the same bounds as the task file's simulation section
    if (const std::string e = simulationStepsError(tf.simulation.dt, tf.simulation.duration); !e.empty())
      throw ConfigError(std::string(duration ? "--duration" : "--dt") + ": " + e);
  return tf;
}
}  // namespace

namespace {
// An earlier run's outputs in DIR (regular files of these names) that this run has not written:
// its view files would replay that run, its figures show it. Those that --plot or --view (or
// the demo's plot) draw again are removed too, silently, so that a failed plot leaves none of
// them stale. A file that cannot be removed is a warning, not a failed run. The figures:
// tools/itasc_plot.py's FIGURES (tests/cli/check_cli_outputs.py compares the two lists).
void removeEarlierOutputs(const std::filesystem::path& dir, const RunArgs& a, bool view_data_written) {
  std::error_code ec;
  for (const char* name : {"view.html", "view_frames.csv", "view_scene.json", "estimates.png", "estimate_errors.png",
                           "laser_distances.png", "paths.png", "tracking_errors.png", "joints.png", "top_view.png"}) {
    const std::filesystem::path p = dir / name;
    const std::string n = name;
    const bool figure = n.ends_with(".png"), page = n == "view.html";
    if ((!figure && !page && view_data_written) || !std::filesystem::is_regular_file(p, ec)) continue;
    const bool drawn_again = page ? a.view : figure && (a.plot || a.plots_follow);
    if (!std::filesystem::remove(p, ec))
      std::fprintf(stderr, "itasc: warning: %s, an earlier run's, could not be removed: %s\n", p.c_str(), ec.message().c_str());
    else if (!a.quiet && !drawn_again)
      std::fprintf(stderr, "itasc: note: removed %s, an earlier run's\n", p.c_str());
  }
}
}  // namespace

int runRun(const RunArgs& a) {
  TaskFile tf = loadWithOverrides(a.task, a.seed, a.dt, a.duration);
  if (a.log_rate) {
    if (!(std::isfinite(*a.log_rate) && *a.log_rate > 0))
    {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%g", *a.log_rate);
      throw ConfigError(std::string("--log-rate ") + buf + ": must be a positive, finite number of rows per second");
    }
    tf.simulation.log_rate = *a.log_rate;
  }
  if (a.view) requireViewer();  // a build without the viewer says so before the run
  const auto sim_ptr = buildSimulator(tf);  // every configuration error surfaces before --out is touched
  Simulator& sim = *sim_ptr;
  if (a.draw_initial) {
    const int redraws = drawInitialEstimate(sim, tf.simulation.seed);
    if (redraws > 0 && !a.quiet)
      std::fprintf(stderr, "itasc: note: %d initial estimate(s) drawn from the prior had no physical solution at q0 and were redrawn\n",
                   redraws);
  }
  // Whether DIR holds an earlier run: only then are that run's outputs removed (below).
  std::error_code ec;
  const std::filesystem::path dir(a.out);
  const bool earlier_run =
      std::filesystem::is_regular_file(dir / "summary.json", ec) || std::filesystem::is_regular_file(dir / "log.csv", ec);
  RunLog log(sim, a.out);
  std::optional<ViewLog> view;  // the view data: at most 60 of log.csv's rows per second
  if (!a.no_view_data) view.emplace(sim, a.out, tf.urdf);
  sim.run([&](const StepRecord& r) {
    log.record(r);
    if (view && log.wroteRow()) view->record(r);
  });
  if (view) view->finish();
  log.finish(a.task);
  if (earlier_run) removeEarlierOutputs(dir, a, view.has_value());
  if (!a.quiet) {
    for (const auto& w : log.warnings()) std::fprintf(stderr, "itasc: warning: %s\n", w.c_str());
    for (const auto& w : log.serviceWarnings()) std::fprintf(stderr, "itasc: warning: %s\n", w.c_str());
  }
  if (!a.quiet) std::printf("itasc: ran '%s' (%.6g s at dt = %.6g s): log in %s/log.csv, summary in %s/summary.json\n",
                            tf.task.name.c_str(), tf.simulation.duration, tf.simulation.dt, a.out.c_str(), a.out.c_str());
  if (a.plot) (void)runPlot(a.out);
  if (a.view) (void)runView(a.out);
  // The task was not served: the robot held in more than kNotServedFraction of the cycles.
  if (log.heldFraction() > kNotServedFraction) {
    std::fprintf(stderr, "itasc: %s: task '%s' not served: the robot held in %.1f%% of the cycles (more than %.0f%%)%s\n",
                 a.allow_failures ? "note" : "error", tf.task.name.c_str(), 100.0 * log.heldFraction(),
                 100.0 * kNotServedFraction, a.allow_failures ? "; --allow-failures: exit 0" : "");
    if (!a.allow_failures) return kExitNotServed;
  }
  return 0;
}

int runPlot(const std::string& dir) {
  if (!std::filesystem::exists(dir + "/log.csv")) throw ConfigError(dir + "/log.csv: no such file (run 'itasc run' first)");
  const std::string script = dataDir() + "/tools/itasc_plot.py";
  if (!std::filesystem::exists(script)) throw ConfigError(script + ": the plotting script is missing");
  // Debian's matplotlib belongs to the system interpreter.
  const char* py = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const std::string cmd = std::string(py) + " '" + script + "' '" + dir + "'";
  std::fflush(stdout);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) throw std::runtime_error("plotting failed (" + cmd + ")");
  return 0;
}

int runBatch(const BatchArgs& a) {
  TaskFile tf = loadWithOverrides(a.task, std::nullopt, std::nullopt, a.duration);
  (void)buildSimulator(tf);
  BatchOptions o;
  o.runs = a.runs;
  o.seed = a.seed;
  o.jobs = a.jobs;
  o.prior_scale = a.prior_scale;
  const auto t0 = std::chrono::steady_clock::now();
  const BatchResult r = itasc::runBatch(tf, o);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);
  if (ec) throw ConfigError(a.out + ": cannot create the output directory: " + ec.message());
  {
    std::ofstream runs(a.out + "/runs.jsonl.partial");
    for (const auto& line : r.run_summaries) runs << line << "\n";
    std::ofstream agg(a.out + "/aggregate.json.partial");
    agg << r.aggregate << "\n";
    if (!runs || !agg) throw ConfigError(a.out + ": write failed");
  }
  std::filesystem::rename(a.out + "/runs.jsonl.partial", a.out + "/runs.jsonl");
  std::filesystem::rename(a.out + "/aggregate.json.partial", a.out + "/aggregate.json");
  std::printf("itasc: %d runs of '%s' (seeds %llu..%llu) in %.1f s: success rate %.1f%%", a.runs, tf.task.name.c_str(),
              static_cast<unsigned long long>(a.seed), static_cast<unsigned long long>(a.seed + static_cast<std::uint64_t>(a.runs) - 1),
              secs, 100.0 * r.success_rate);
  std::printf(", ended held %.1f%%", 100.0 * r.ended_held_rate);
  if (a.prior_scale != 1.0) std::printf(", prior scale %g", a.prior_scale);
  std::printf(", initial estimates redrawn %ld (%.1f%% of the draws)", r.initial_redraws, 100.0 * r.redraw_rate);
  if (!r.mean_nees.empty())
    std::printf(", median over runs of the run's NEES median after 1 s %.3g (p90 %.3g)"
                ", average NEES in its 95%% band [%.3g, %.3g] at %.1f%% of the cycles after 1 s",
                r.nees_median, r.nees_median_p90, r.nees_band_low, r.nees_band_high, 100.0 * r.nees_fraction_in_band);
  std::printf("\nitasc: %s/runs.jsonl, %s/aggregate.json\n", a.out.c_str(), a.out.c_str());
  if (r.runs_not_served > 0) {
    std::fprintf(stderr, "itasc: warning: in %ld of %d runs a feature was not served, or the robot held, in more than 1%% of the cycles:\n",
                 r.runs_not_served, a.runs);
    for (const auto& w : r.service_warnings) std::fprintf(stderr, "itasc: warning:   %s\n", w.c_str());
  }
  return 0;
}

int runDemo() {
  RunArgs a;
  a.task = dataDir() + "/examples/fig3_plane_barrel.yaml";
  a.out = "out/fig3_plane_barrel";
  a.plots_follow = std::filesystem::exists(dataDir() + "/tools/itasc_plot.py");  // plotted below
  std::printf("itasc: the laser tracing demo (the paper's Fig. 3): %s\n", a.task.c_str());
  const int rc = runRun(a);
  if (rc == 0) {  // what the run shows, from its summary
    std::ifstream in(a.out + "/summary.json");
    const nlohmann::json j = nlohmann::json::parse(in);
    std::printf("%-10s %12s %12s %12s %14s\n", "estimate", "initial", "final", "true", "converged at");
    for (const auto& [name, e] : j["estimation"].items()) {
      const double k = e["unit"] == "rad" ? 180.0 / M_PI : 1.0;
      const char* unit = e["unit"] == "rad" ? "deg" : "m";
      std::printf("%-10s %8.4f %-3s %8.4f %-3s %8.4f %-3s %12s\n", name.c_str(), e["initial"].get<double>() * k, unit,
                  e["final"].get<double>() * k, unit, e["true_final"].get<double>() * k, unit,
                  e["converged_at_s"].is_null() ? "never" : (std::to_string(e["converged_at_s"].get<double>()).substr(0, 5) + " s").c_str());
    }
    for (const auto& [name, c] : j["tracking"].items())
      if (c.contains("true_spot_rms_after_transient_m"))
        std::printf("path %-6s true laser spot RMS error after %.0f s: %.3f mm\n", name.c_str(), j["transient_s"].get<double>(),
                    1e3 * c["true_spot_rms_after_transient_m"].get<double>());
  }
  if (rc == 0 && a.plots_follow) {
    runPlot(a.out);
    std::printf("itasc: figures in %s/*.png\n", a.out.c_str());
  }
  return rc;
}

}  // namespace itasc::cli
