#pragma once
// Monte-Carlo batches: N seeded variations of one task, run on all cores.
//
// Run i uses seed S + i for every noise source of the simulation (laser noise, encoders) and,
// from an independent stream of the same seed, draws the initial estimate of every estimated
// coordinate from its prior: chi_u,0 = chi_u,true + e, e ~ N(0, diag((K sigma)^2)), where K is
// the prior scale (--prior-scale, default 1), and the filter starts with that covariance. Runs
// are independent, so the results do not depend on the number of jobs.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "itasc/io/task_file.hpp"
#include "itasc/sim/simulator.hpp"

namespace itasc {

struct BatchOptions {
  int runs = 1;
  std::uint64_t seed = 1;
  int jobs = 0;                     ///< 0: std::thread::hardware_concurrency()
  bool draw_initial_estimates = true;
  /// K: the prior sigma of every estimated coordinate times K, for the draw and the filter's
  /// initial covariance (positive and finite).
  double prior_scale = 1.0;
  /// Changes run i's copy of the task before its simulator is built (itasc study --geometry
  /// random: that run's drawn geometry); empty: every run uses the task as it is. Called from
  /// the worker threads: it must depend on i only.
  std::function<void(int run, TaskFile& tf)> per_run_task;
};

/// Step times of many cycles pooled for quantiles without keeping every sample: bins 2% wide
/// on a log scale from 0.1 us to 10 s (a quantile is the geometric centre of its bin, within
/// 1% of the sample's), counts only, so merging is exact and independent of the order.
class StepTimeHistogram {
 public:
  void add(double seconds);
  void merge(const StepTimeHistogram& other);
  /// The p-quantile in seconds (the bin holding the ceil(p n)-th smallest sample); NaN if empty.
  double quantile(double p) const;
  long count() const { return n_; }

 private:
  std::vector<std::uint32_t> bins_;
  long n_ = 0;
};

struct BatchResult {
  std::vector<std::string> run_summaries;  ///< one JSON object (one line) per run, in run order
  std::string aggregate;                   ///< JSON: success rate, convergence times, NEES
  /// NEES statistics across runs: per cycle the average over runs, and the fraction of cycles
  /// after the transient whose average lies in the two-sided 95% chi-square band.
  std::vector<double> mean_nees;
  double nees_fraction_in_band = 0.0;
  double nees_band_low = 0.0, nees_band_high = 0.0;  ///< band of the average NEES
  double success_rate = 0.0;  ///< runs whose every estimate converged and stayed within tolerance
  long initial_redraws = 0;   ///< infeasible initial estimates redrawn, over all runs
  /// initial_redraws / (initial_redraws + runs): the fraction of the draws without a physical
  /// solution at q0 (each run ends with one feasible draw).
  double redraw_rate = 0.0;
  /// Runs in which the robot was held (a failed cycle: a controlled stop, or the solver failed)
  /// for more than 1 s in all.
  double ended_held_rate = 0.0;
  /// Runs in which a feature was not served, or the robot held, in more than 1% of the cycles
  /// (RunLog::serviceWarnings), and the warnings of the first five of them.
  long runs_not_served = 0;
  std::vector<std::string> service_warnings;
  /// Median and 90% quantile over runs of each run's NEES median after the transient.
  double nees_median = 0.0, nees_median_p90 = 0.0;
  /// Time average after the transient (1 s) of the Monte-Carlo average NEES (NaN: nothing
  /// estimated).
  double nees_time_average = 0.0;
  /// Runs whose own NEES median after the transient lies above the 99% quantile of chi^2(n),
  /// n = the number of estimated coordinates (overconfident runs), over all runs.
  double overconfident_rate = 0.0;
  double nees_chi2_99 = 0.0;  ///< that quantile
  /// p50 and p90 over the runs with a convergence time (NaN if none).
  double convergence_p50 = 0.0, convergence_p90 = 0.0;
  /// Every cycle of every run pooled: the median and the 99% quantile of the step time (s).
  double step_time_median = 0.0, step_time_p99 = 0.0;
};

/// The p-quantile of sorted values by the nearest rank, v[round(p (n - 1))] (the batch's
/// convention, p in [0, 1]); NaN if empty.
double sortedQuantile(const std::vector<double>& sorted, double p);

/// Runs f(0) .. f(n - 1) on `jobs` threads (0: all cores). An exception in f(i) is kept (the
/// first, as "<label(i)>: <what>") and thrown as ConfigError after every thread has stopped.
void parallelFor(int n, int jobs, const std::function<void(int)>& f, const std::function<std::string(int)>& label);

/// Restarts the simulator's estimator from an initial estimate drawn from the prior around
/// the truth (chi_u,true + e, e ~ N(0, diag((K sigma)^2)), K = prior_scale; the filter's
/// covariance diag((K sigma)^2)), with a stream derived from `seed`.
/// A draw in which the model has no physical solution at q0 (a loop that does not close,
/// a laser spot behind its laser, a laser inside the estimated barrel: the Controller refuses
/// such nominal values as a configuration error) is redrawn: the initial estimates follow the
/// prior truncated to the feasible set, while the filter starts from the full prior's
/// covariance (slightly conservative). Returns the number of redraws; throws ConfigError if
/// 1000 draws in a row are infeasible.
int drawInitialEstimate(Simulator& sim, std::uint64_t seed, double prior_scale = 1.0);

/// Runs the batch: run i with seed S + i (and its initial estimate drawn from the prior), then
/// aggregates. The one run-and-aggregate path of itasc batch and itasc study. Throws
/// ConfigError on bad options or task errors.
BatchResult runBatch(const TaskFile& tf, const BatchOptions& options);

/// Quantile of the chi-square distribution with k degrees of freedom (Wilson-Hilferty). Of the
/// 99% quantile against the table: relative error 2.0e-3 at k = 5 (15.117 for 15.086), 1.3e-3 at
/// k = 10, smaller for larger k (tests/unit/test_study.cpp).
double chiSquareQuantile(double p, double k);

}  // namespace itasc
