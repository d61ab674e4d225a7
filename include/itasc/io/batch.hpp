#pragma once
// Monte-Carlo batches: N seeded variations of one task, run on all cores.
//
// Run i uses seed S + i for every noise source of the simulation (laser noise, encoders) and,
// from an independent stream of the same seed, draws the initial estimate of every estimated
// coordinate from its prior: chi_u,0 = chi_u,true + e, e ~ N(0, diag((K sigma)^2)), where K is
// the prior scale (--prior-scale, default 1), and the filter starts with that covariance. Runs
// are independent, so the results do not depend on the number of jobs.

#include <cstdint>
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
};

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

/// Runs the batch. Throws ConfigError on bad options or task errors.
BatchResult runBatch(const TaskFile& tf, const BatchOptions& options);

/// Quantile of the chi-square distribution with k degrees of freedom (Wilson-Hilferty; relative
/// error below 1e-3 for k >= 10).
double chiSquareQuantile(double p, double k);

}  // namespace itasc
