#include "itasc/io/study.hpp"

// itasc study (study.hpp): loads one task per estimator configuration, draws the geometries
// once, then runs one batch per configuration and prior scale through runBatch, the batch's own
// run-and-aggregate path, and tabulates the cells.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>

#include "itasc/error.hpp"
#include "itasc/io/run_log.hpp"
#include "itasc/task/virtual_kinematic_chain.hpp"

namespace itasc {

namespace {

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

int coordinate(const Task& t, const char* name) {
  for (std::size_t i = 0; i < t.uncertainty.size(); ++i)
    if (t.uncertainty[i].name == name) return static_cast<int>(i);
  throw ConfigError(std::string("--geometry random: task '") + t.name + "' has no uncertainty coordinate '" + name +
                    "' (it draws the laser tasks' alpha_a, beta_a: the plane's tilt, and xu_b, yu_b: the barrel's axis)");
}

VirtualKinematicChain& barrel(Task& t) {
  for (auto& f : t.features)
    if (std::string(f.typeName()) == "laser_on_cylinder") return f;
  throw ConfigError("--geometry random: task '" + t.name + "' has no laser_on_cylinder feature (the barrel's radius)");
}

// A uniform number in [0, 1) from 53 bits: the same on every standard library (std::
// distributions are not).
double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

constexpr double kMaxTilt = 10.0 * M_PI / 180.0;
constexpr double kRadiusLow = 0.15, kRadiusHigh = 0.35, kShift = 0.1;
constexpr int kMaxGeometryDraws = 100;

}  // namespace

GeometryDraw drawGeometry(std::uint64_t seed, int attempt, double file_radius, double file_xu, double file_yu) {
  std::mt19937_64 rng(seed ^ 0xd1b54a32d192ed03ULL);  // independent of the noise and the initial estimate
  rng.discard(static_cast<unsigned long long>(5 * attempt));
  GeometryDraw g;
  // Uniform over the spherical cap: cos(tilt) uniform in [cos 10 deg, 1].
  const double c = 1.0 - uniform(rng) * (1.0 - std::cos(kMaxTilt));
  g.tilt = std::acos(std::min(1.0, c));
  g.azimuth = 2.0 * M_PI * uniform(rng);
  // n = Rx(alpha) Ry(beta) e_z = (sin b, -sin a cos b, cos a cos b).
  const double nx = std::sin(g.tilt) * std::cos(g.azimuth), ny = std::sin(g.tilt) * std::sin(g.azimuth);
  g.beta = std::asin(nx);
  g.alpha = std::atan2(-ny, std::cos(g.tilt));
  g.radius = kRadiusLow + (kRadiusHigh - kRadiusLow) * uniform(rng);
  g.xu = file_xu + (g.radius - file_radius) + kShift * (2.0 * uniform(rng) - 1.0);
  g.yu = file_yu + kShift * (2.0 * uniform(rng) - 1.0);
  g.redraws = attempt;
  return g;
}

void applyGeometry(Task& task, const GeometryDraw& g) {
  const std::pair<const char*, double> values[] = {{"alpha_a", g.alpha}, {"beta_a", g.beta}, {"xu_b", g.xu}, {"yu_b", g.yu}};
  for (const auto& [name, v] : values) {
    auto& u = task.uncertainty[static_cast<std::size_t>(coordinate(task, name))];
    u.true_value = v;
    u.value = v;  // the nominal estimate feasible at q0; runs draw theirs around the truth
  }
  VirtualKinematicChain& f = barrel(task);
  VirtualKinematicChain b = makeLaserOnCylinder(f.name, f.o1, f.o2, g.radius);
  b.initial = f.initial;
  b.on_loss = f.on_loss;
  f = std::move(b);
}

GeometryDraw drawServedGeometry(const TaskFile& tf, std::uint64_t seed) {
  Task probe = tf.task;
  const double r0 = barrel(probe).radius;
  const double x0 = probe.uncertainty[static_cast<std::size_t>(coordinate(probe, "xu_b"))].trueValue();
  const double y0 = probe.uncertainty[static_cast<std::size_t>(coordinate(probe, "yu_b"))].trueValue();
  for (int attempt = 0; attempt < kMaxGeometryDraws; ++attempt) {
    const GeometryDraw g = drawGeometry(seed, attempt, r0, x0, y0);
    Task known = tf.task;
    applyGeometry(known, g);
    for (auto& u : known.uncertainty) {  // the geometry known: the model is the world
      u.value = u.trueValue();
      u.estimated = false;
      u.sigma = 0;
    }
    SimulationOptions so = tf.simulation;
    so.seed = seed;
    try {
      Simulator sim(known, so);  // every loop closes at q0, or ConfigError
      RunLog log(sim, "", false);
      sim.run([&](const StepRecord& r) { log.record(r); });
      if (log.heldFraction() == 0.0 && log.serviceWarnings().empty()) return g;
    } catch (const ConfigError&) {  // no physical solution at q0: drawn again
    }
  }
  throw ConfigError("--geometry random: " + std::to_string(kMaxGeometryDraws) + " geometries in a row drawn for seed " +
                    std::to_string(seed) + " leave task '" + tf.task.name + "' not served with the geometry known");
}

std::vector<TaskFile> loadStudyTasks(const std::string& task_path, const StudyOptions& o) {
  if (o.estimators.empty()) throw ConfigError("--estimators: an empty list (give e.g. ekf,ukf,multi_hypothesis+ekf)");
  if (o.prior_scales.empty()) throw ConfigError("--prior-scale: an empty list (give e.g. 1,2,3,5)");
  if (o.runs < 1) throw ConfigError("--runs " + std::to_string(o.runs) + ": must be at least 1");
  std::set<std::string> seen;
  for (const auto& e : o.estimators) {
    if (e.empty()) throw ConfigError("--estimators: an empty entry in the list (ekf, ukf, particle, multi_hypothesis or FIRST+SECOND)");
    if (!seen.insert(e).second) throw ConfigError("--estimators: '" + e + "' is given twice");
  }
  std::set<double> scales;
  for (double k : o.prior_scales) {
    if (!(k > 0) || !std::isfinite(k)) throw ConfigError("--prior-scale " + fmt(k) + ": every prior scale must be a positive, finite factor");
    if (!scales.insert(k).second) throw ConfigError("--prior-scale " + fmt(k) + ": given twice");
  }
  std::vector<TaskFile> tasks;
  for (const auto& e : o.estimators) {
    TaskFile tf = loadTaskFileWithEstimator(task_path, e);
    if (o.duration != 0) {
      if (!(o.duration > 0) || !std::isfinite(o.duration))
        throw ConfigError("--duration " + fmt(o.duration) + ": must be a positive, finite number of seconds");
      tf.simulation.duration = o.duration;
      if (const std::string err = simulationStepsError(tf.simulation.dt, tf.simulation.duration); !err.empty())
        throw ConfigError("--duration: " + err);
    }
    if (tf.task.estimatedIndices().empty())
      throw ConfigError(task_path + ": the task estimates nothing: a study compares estimators of estimated coordinates");
    try {  // the estimator is built with the controller: its errors are the configuration's
      Simulator probe(tf.task, tf.simulation);
    } catch (const ConfigError& err) {
      throw ConfigError("--estimators " + e + ": " + task_path + ": " + err.what());
    }
    if (o.random_geometry) {  // what the geometry needs, before anything runs
      Task t = tf.task;
      applyGeometry(t, drawGeometry(o.seed, 0, barrel(t).radius, 0, 0));
    }
    tasks.push_back(std::move(tf));
  }
  return tasks;
}

StudyResult runStudy(const std::string& task_path, const StudyOptions& o,
                     const std::function<void(const std::string&)>& progress) {
  const std::vector<TaskFile> tasks = loadStudyTasks(task_path, o);
  StudyResult res;
  if (o.random_geometry) {  // once per run, shared by every cell: paired
    res.geometries.resize(static_cast<std::size_t>(o.runs));
    parallelFor(o.runs, o.jobs, [&](int i) {
      res.geometries[static_cast<std::size_t>(i)] = drawServedGeometry(tasks.front(), o.seed + static_cast<std::uint64_t>(i));
    }, [&](int i) { return "study: geometry of run " + std::to_string(i); });
    for (const auto& g : res.geometries) res.geometry_redraws += g.redraws;
    res.geometry_redraw_rate = static_cast<double>(res.geometry_redraws) / static_cast<double>(res.geometry_redraws + o.runs);
    if (progress)
      progress("geometries: " + std::to_string(o.runs) + " drawn, " + std::to_string(res.geometry_redraws) +
               " redrawn (not served with the geometry known)");
  }
  const std::string geometry = o.random_geometry ? "random" : "file";
  nlohmann::json rows = nlohmann::json::array();
  std::ostringstream csv;
  csv << "task,geometry,estimator,prior_scale,runs,first_seed,success_rate,ended_held_rate,convergence_p50_s,"
         "convergence_p90_s,nees_time_average,overconfident_rate,nees_chi2_99,nees_median,step_time_median_us,"
         "step_time_p99_us,initial_estimate_redraw_rate,geometry_redraw_rate,runs_not_served\n";
  auto cell = [](double v) { return std::isfinite(v) ? fmt(v) : std::string(); };
  for (std::size_t c = 0; c < tasks.size(); ++c) {
    for (double k : o.prior_scales) {
      BatchOptions bo;
      bo.runs = o.runs;
      bo.seed = o.seed;
      bo.jobs = o.jobs;
      bo.prior_scale = k;
      if (o.random_geometry)
        bo.per_run_task = [&res](int i, TaskFile& tf) { applyGeometry(tf.task, res.geometries[static_cast<std::size_t>(i)]); };
      StudyCell sc{o.estimators[c], k, runBatch(tasks[c], bo)};
      const BatchResult& r = sc.result;
      nlohmann::json row = {{"estimator", sc.estimator},
                            {"prior_scale", k},
                            {"geometry", geometry},
                            {"runs", o.runs},
                            {"first_seed", o.seed},
                            {"success_rate", r.success_rate},
                            {"ended_held_rate", r.ended_held_rate},
                            {"convergence_time_s", {{"p50", r.convergence_p50}, {"p90", r.convergence_p90}}},
                            {"nees_time_average_after_1s", r.nees_time_average},
                            {"overconfident_rate", r.overconfident_rate},
                            {"nees_chi2_99", r.nees_chi2_99},
                            {"nees_median_over_runs", r.nees_median},
                            {"step_time_us", {{"median", 1e6 * r.step_time_median}, {"p99", 1e6 * r.step_time_p99}}},
                            {"initial_estimate_redraw_rate", r.redraw_rate},
                            {"geometry_redraw_rate", o.random_geometry ? nlohmann::json(res.geometry_redraw_rate) : nlohmann::json()},
                            {"runs_not_served", r.runs_not_served}};
      rows.push_back(row);
      csv << tasks[c].task.name << "," << geometry << "," << sc.estimator << "," << fmt(k) << "," << o.runs << "," << o.seed
          << "," << cell(r.success_rate) << "," << cell(r.ended_held_rate) << "," << cell(r.convergence_p50) << ","
          << cell(r.convergence_p90) << "," << cell(r.nees_time_average) << "," << cell(r.overconfident_rate) << ","
          << cell(r.nees_chi2_99) << "," << cell(r.nees_median) << "," << cell(1e6 * r.step_time_median) << ","
          << cell(1e6 * r.step_time_p99) << "," << cell(r.redraw_rate) << ","
          << (o.random_geometry ? cell(res.geometry_redraw_rate) : std::string()) << "," << r.runs_not_served << "\n";
      if (progress) {
        // A quantile over no converged run is NaN: "n/a" in the line (the files keep their null).
        auto secs = [](double v) {
          char b[32];
          if (std::isfinite(v)) std::snprintf(b, sizeof b, "%.3g s", v);
          else std::snprintf(b, sizeof b, "n/a");
          return std::string(b);
        };
        char line[400];
        std::snprintf(line, sizeof line,
                      "%s x%g: success %.1f%%, ended held %.1f%%, convergence p50 %s p90 %s, average NEES %.3g, "
                      "overconfident %.1f%%, step median %.3g us p99 %.3g us, redrawn %.1f%%",
                      sc.estimator.c_str(), k, 100 * r.success_rate, 100 * r.ended_held_rate,
                      secs(r.convergence_p50).c_str(), secs(r.convergence_p90).c_str(), r.nees_time_average,
                      100 * r.overconfident_rate, 1e6 * r.step_time_median, 1e6 * r.step_time_p99, 100 * r.redraw_rate);
        progress(line);
      }
      res.cells.push_back(std::move(sc));
    }
  }
  nlohmann::json j;
  // The name the task file gives (the override leaves it), for the figure's title.
  j["task"] = task_path;
  j["task_name"] = tasks.front().task.name;
  j["geometry"] = geometry;
  j["runs"] = o.runs;
  j["seeds"] = {o.seed, o.seed + static_cast<std::uint64_t>(o.runs) - 1};
  j["estimators"] = o.estimators;
  j["prior_scales"] = o.prior_scales;
  j["duration_s"] = tasks.front().simulation.duration;
  j["definitions"] = {
      {"paired", "run i of every cell uses seed first_seed + i: the same noise, the same initial estimate draw (and geometry)"},
      {"success_rate", "every estimate within tolerance (2 mm, 0.3 deg by default) from some time to the end (as itasc batch)"},
      {"ended_held_rate", "runs with the robot held (a failed cycle) for more than 1 s in all (as itasc batch)"},
      {"convergence_time_s", "p50 and p90 over the runs that converged of the time the last estimate entered its tolerance for good"},
      {"nees_time_average_after_1s", "the time average after 1 s of the Monte-Carlo average NEES"},
      {"overconfident_rate", "runs whose own NEES median after 1 s exceeds the 99% quantile of chi2(n), nees_chi2_99"},
      {"step_time_us", "Controller::step wall clock, every cycle of every run pooled; load-dependent"},
      {"initial_estimate_redraw_rate", "infeasible initial draws (no physical solution at q0) / all draws"},
      {"geometry_redraw_rate", "geometries not served with the geometry known / all geometries drawn"}};
  if (o.random_geometry) {
    nlohmann::json g = nlohmann::json::array();
    for (const auto& d : res.geometries)
      g.push_back({{"tilt_deg", d.tilt * 180 / M_PI}, {"azimuth_deg", d.azimuth * 180 / M_PI}, {"alpha_a", d.alpha},
                   {"beta_a", d.beta}, {"radius", d.radius}, {"xu_b", d.xu}, {"yu_b", d.yu}, {"redraws", d.redraws}});
    j["geometries"] = g;
    j["geometry_redraws"] = res.geometry_redraws;
    j["geometry_redraw_rate"] = res.geometry_redraw_rate;
  }
  j["rows"] = rows;
  res.json = j.dump(2);
  res.csv = csv.str();
  return res;
}

}  // namespace itasc
