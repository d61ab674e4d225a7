#include "itasc/io/batch.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "itasc/error.hpp"
#include "itasc/io/run_log.hpp"

namespace itasc {

double chiSquareQuantile(double p, double k) {
  // Inverse normal by Acklam's rational approximation (|error| < 1.2e-9), then Wilson-Hilferty.
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02, -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00, 2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  double z;
  if (p < 0.02425) {
    const double q = std::sqrt(-2 * std::log(p));
    z = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) / ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p > 1 - 0.02425) {
    const double q = std::sqrt(-2 * std::log(1 - p));
    z = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) / ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else {
    const double q = p - 0.5, r = q * q;
    z = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  }
  const double h = 2.0 / (9.0 * k);
  const double w = 1.0 - h + z * std::sqrt(h);
  return k * w * w * w;
}

namespace {
constexpr double kHistLow = 1e-7;            // s: the first bin's lower edge
constexpr double kHistRatio = 1.02;          // each bin 2% wide
constexpr std::size_t kHistBins = 931;       // up to 1e-7 * 1.02^931 = 10 s
}  // namespace

void StepTimeHistogram::add(double seconds) {
  if (bins_.empty()) bins_.assign(kHistBins, 0);
  std::size_t b = 0;
  if (seconds > kHistLow) {
    const double k = std::log(seconds / kHistLow) / std::log(kHistRatio);
    b = std::min(kHistBins - 1, static_cast<std::size_t>(std::isfinite(k) ? k : static_cast<double>(kHistBins)));
  }
  ++bins_[b];
  ++n_;
}

void StepTimeHistogram::merge(const StepTimeHistogram& o) {
  if (o.bins_.empty()) return;
  if (bins_.empty()) bins_.assign(kHistBins, 0);
  for (std::size_t b = 0; b < kHistBins; ++b) bins_[b] += o.bins_[b];
  n_ += o.n_;
}

double StepTimeHistogram::quantile(double p) const {
  if (n_ == 0) return std::nan("");
  const long rank = std::max(1L, static_cast<long>(std::ceil(p * static_cast<double>(n_))));
  long seen = 0;
  for (std::size_t b = 0; b < kHistBins; ++b) {
    seen += bins_[b];
    if (seen >= rank) return kHistLow * std::pow(kHistRatio, static_cast<double>(b) + 0.5);
  }
  return kHistLow * std::pow(kHistRatio, static_cast<double>(kHistBins) - 0.5);
}

double sortedQuantile(const std::vector<double>& v, double p) {
  if (v.empty()) return std::nan("");
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5))];
}

void parallelFor(int n, int jobs_wanted, const std::function<void(int)>& f, const std::function<std::string(int)>& label) {
  if (n <= 0) return;
  const int jobs = std::max(1, std::min(n, jobs_wanted > 0 ? jobs_wanted : static_cast<int>(std::thread::hardware_concurrency())));
  std::atomic<int> next{0};
  std::mutex error_mutex;
  std::string error;
  int error_index = n;
  auto worker = [&]() {
    for (int i = next++; i < n; i = next++) {
      try {
        f(i);
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (i < error_index) {  // the first failing index, whatever the thread order
          error_index = i;
          error = label(i) + ": " + e.what();
        }
      }
    }
  };
  std::vector<std::thread> threads;
  for (int k = 0; k < jobs; ++k) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  if (!error.empty()) throw ConfigError(error);
}

int drawInitialEstimate(Simulator& sim, std::uint64_t seed, double prior_scale) {
  if (!(prior_scale > 0) || !std::isfinite(prior_scale))
    throw ConfigError("--prior-scale " + std::to_string(prior_scale) + ": must be a positive, finite factor");
  const Task& t = sim.task();
  const auto& est = sim.controller().estimatedIndices();
  if (est.empty()) return 0;
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);  // an independent stream of the run's seed
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::VectorXd mean(static_cast<Eigen::Index>(est.size()));
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(mean.size(), mean.size());
  constexpr int kMaxDraws = 1000;
  for (int draw = 0; draw < kMaxDraws; ++draw) {
    for (std::size_t k = 0; k < est.size(); ++k) {
      const double s = prior_scale * t.uncertainty[static_cast<std::size_t>(est[k])].sigma;
      mean[static_cast<Eigen::Index>(k)] = sim.trueChiu()[est[k]] + s * g(rng);
      P(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k)) = s * s;
    }
    if (sim.controller().resetEstimate(mean, P)) return draw;
  }
  throw ConfigError("task '" + t.name + "': " + std::to_string(kMaxDraws) +
                    " initial estimates drawn from the prior in a row leave the model without a physical solution "
                    "at q0 (a loop that does not close, a laser spot behind its laser): the prior is far too wide");
}

BatchResult runBatch(const TaskFile& tf, const BatchOptions& o) {
  if (o.runs < 1) throw ConfigError("batch: --runs must be at least 1");
  if (!(o.prior_scale > 0) || !std::isfinite(o.prior_scale))
    throw ConfigError("batch: --prior-scale must be a positive, finite factor");
  const auto est = tf.task.estimatedIndices();
  // Configuration errors surface here, before any thread starts.
  { Simulator probe(tf.task, tf.simulation); }

  struct Outcome {
    std::string summary;
    std::vector<double> nees;
    bool converged = false;
    double convergence_time = std::nan("");
    int redraws = 0;
    double held_s = 0.0;                 // time with the robot held (or the solver failed)
    std::string service_warning;         // the first of RunLog::serviceWarnings, if any
    double nees_median = std::nan("");  // the run's NEES median after the transient
    StepTimeHistogram step_times;
  };
  std::vector<Outcome> out(static_cast<std::size_t>(o.runs));
  parallelFor(o.runs, o.jobs, [&](int i) {
    SimulationOptions so = tf.simulation;
    so.seed = o.seed + static_cast<std::uint64_t>(i);
    TaskFile local;
    if (o.per_run_task) {
      local = tf;
      o.per_run_task(i, local);
    }
    const Task& task = o.per_run_task ? local.task : tf.task;
    Simulator sim(task, so);
    const int redraws = o.draw_initial_estimates && !est.empty() ? drawInitialEstimate(sim, so.seed, o.prior_scale) : 0;
    RunLog log(sim, "", false);
    Outcome& res = out[static_cast<std::size_t>(i)];
    sim.run([&](const StepRecord& r) {
      log.record(r);
      res.step_times.add(r.step_seconds);
    });
    nlohmann::json j = nlohmann::json::parse(log.summaryJson(tf.path));
    j["run"] = i;
    j["initial_estimate_redraws"] = redraws;
    res.summary = j.dump();
    res.redraws = redraws;
    res.held_s = j["status_counts"]["failed"].get<double>() * so.dt;
    if (const auto w = log.serviceWarnings(); !w.empty()) res.service_warning = w.front();
    if (j.contains("nees") && j["nees"]["median_after_transient"].is_number())
      res.nees_median = j["nees"]["median_after_transient"].get<double>();
    res.nees = log.neesHistory();
    res.converged = log.allConverged();
    res.convergence_time = log.convergenceTime();
  }, [](int i) { return "batch: run " + std::to_string(i); });

  BatchResult r;
  std::vector<double> times, nees_medians;
  int ok = 0, held = 0, overconfident = 0;
  StepTimeHistogram step_times;
  r.nees_chi2_99 = est.empty() ? std::nan("") : chiSquareQuantile(0.99, static_cast<double>(est.size()));
  for (const auto& x : out) {
    r.run_summaries.push_back(x.summary);
    ok += x.converged;
    held += x.held_s > 1.0;
    overconfident += std::isfinite(x.nees_median) && x.nees_median > r.nees_chi2_99;
    step_times.merge(x.step_times);
    if (!x.service_warning.empty()) {
      ++r.runs_not_served;
      if (r.service_warnings.size() < 5)
        r.service_warnings.push_back("run " + std::to_string(&x - out.data()) + " (seed " +
                                     std::to_string(o.seed + static_cast<std::uint64_t>(&x - out.data())) +
                                     "): " + x.service_warning);
    }
    r.initial_redraws += x.redraws;
    if (std::isfinite(x.convergence_time)) times.push_back(x.convergence_time);
    if (std::isfinite(x.nees_median)) nees_medians.push_back(x.nees_median);
  }
  r.success_rate = static_cast<double>(ok) / o.runs;
  r.ended_held_rate = static_cast<double>(held) / o.runs;
  r.overconfident_rate = static_cast<double>(overconfident) / o.runs;
  r.redraw_rate = static_cast<double>(r.initial_redraws) / static_cast<double>(r.initial_redraws + o.runs);
  r.step_time_median = step_times.quantile(0.5);
  r.step_time_p99 = step_times.quantile(0.99);
  std::sort(nees_medians.begin(), nees_medians.end());
  r.nees_median = sortedQuantile(nees_medians, 0.5);
  r.nees_median_p90 = sortedQuantile(nees_medians, 0.9);
  std::sort(times.begin(), times.end());
  r.convergence_p50 = sortedQuantile(times, 0.5);
  r.convergence_p90 = sortedQuantile(times, 0.9);
  r.nees_time_average = std::nan("");
  nlohmann::json agg;
  agg["task"] = tf.path;
  agg["runs"] = o.runs;
  agg["first_seed"] = o.seed;
  agg["initial_estimates_drawn_from_prior"] = o.draw_initial_estimates;
  agg["prior_scale"] = o.prior_scale;
  agg["initial_estimate_redraws"] = r.initial_redraws;
  agg["initial_estimate_redraw_rate"] = r.redraw_rate;
  agg["ended_held_rate"] = r.ended_held_rate;
  agg["ended_held_definition"] =
      "the robot held (a failed cycle: a controlled stop, by a feature's on_loss: hold, a required feature, or a "
      "watchdog with on_timeout: hold; or the solver failed) for more than 1 s in all";
  agg["runs_not_served"] = r.runs_not_served;
  agg["runs_not_served_definition"] = "runs in which a feature was not served, or the robot held, in more than 1% of the cycles";
  agg["initial_estimate_rule"] =
      "drawn from the prior around the truth; a draw without a physical solution at q0 (a loop that does not close, "
      "a laser spot behind its laser) is redrawn";
  agg["success_rate"] = r.success_rate;
  agg["success_definition"] = "every estimate within tolerance (2 mm, 0.3 deg by default) from some time to the end";
  agg["convergence_time_s"] = {{"p50", r.convergence_p50}, {"p90", r.convergence_p90}, {"p99", sortedQuantile(times, 0.99)},
                               {"max", times.empty() ? std::nan("") : times.back()}};
  agg["step_time_us"] = {{"median", 1e6 * r.step_time_median}, {"p99", 1e6 * r.step_time_p99},
                         {"definition", "every cycle of every run pooled (bins 2% wide); wall clock, load-dependent"}};
  if (!est.empty() && !out.front().nees.empty()) {
    const std::size_t steps = out.front().nees.size();
    r.mean_nees.assign(steps, 0.0);
    for (const auto& x : out)
      for (std::size_t k = 0; k < steps && k < x.nees.size(); ++k) r.mean_nees[k] += x.nees[k] / o.runs;
    const double dof = static_cast<double>(o.runs) * static_cast<double>(est.size());
    r.nees_band_low = chiSquareQuantile(0.025, dof) / o.runs;
    r.nees_band_high = chiSquareQuantile(0.975, dof) / o.runs;
    long in = 0, counted = 0;
    const double transient = 1.0;
    for (std::size_t k = 0; k < steps; ++k) {
      if (static_cast<double>(k) * tf.simulation.dt < transient) continue;
      ++counted;
      in += r.mean_nees[k] >= r.nees_band_low && r.mean_nees[k] <= r.nees_band_high;
    }
    r.nees_fraction_in_band = counted ? static_cast<double>(in) / static_cast<double>(counted) : 0.0;
    double mean = 0;
    for (std::size_t k = 0; k < steps; ++k)
      if (static_cast<double>(k) * tf.simulation.dt >= transient) mean += r.mean_nees[k] / static_cast<double>(counted);
    r.nees_time_average = counted ? mean : std::nan("");
    nlohmann::json series = nlohmann::json::array();
    const std::size_t stride = std::max<std::size_t>(1, static_cast<std::size_t>(0.1 / tf.simulation.dt + 0.5));
    for (std::size_t k = 0; k < steps; k += stride)
      series.push_back({static_cast<double>(k) * tf.simulation.dt, r.mean_nees[k]});
    agg["nees_average_every_0.1s"] = series;
    agg["nees"] = {{"dimension", est.size()},
                   {"median_over_runs_of_run_median_after_1s", r.nees_median},
                   {"p90_over_runs_of_run_median_after_1s", r.nees_median_p90},
                   {"band_95_of_average", {r.nees_band_low, r.nees_band_high}},
                   {"fraction_of_cycles_in_band_after_1s", r.nees_fraction_in_band},
                   {"average_after_1s", r.nees_time_average},
                   {"chi2_99_quantile", r.nees_chi2_99},
                   {"overconfident_rate", r.overconfident_rate},
                   {"overconfident_definition", "runs whose own NEES median after 1 s exceeds the chi2(dimension) 99% quantile"}};
  }
  r.aggregate = agg.dump(2);
  return r;
}

}  // namespace itasc
