#pragma once
// Options of the estimators (estimator.hpp) and of the start-up batch, in the estimation
// layer: the task model holds one.

#include <cstdint>

namespace itasc {

struct EstimatorOptions {
  /// Which estimator (estimation/make_estimator.hpp): the extended Kalman filter of the paper,
  /// the unscented Kalman filter (unscented_kalman_filter.hpp), the particle filter
  /// (particle_filter.hpp), the multi-hypothesis start (multi_hypothesis_start.hpp) or the
  /// sliding-window smoother (sliding_window_smoother.hpp).
  enum class Type { Ekf, Ukf, Particle, MultiHypothesis, Smoother } type = Type::Ekf;
  /// Mahalanobis gate on each scalar innovation: rejected if nu^2 / S > gate (default 16,
  /// i.e. 4 sigma; a consistent filter rejects 6e-5 of good readings).
  double gate = 16.0;
  /// Gate lock-out: when this many consecutive readings of one measurement fall outside the gate
  /// (the last of them is not gated), the filter, not the sensor, is taken to be wrong
  /// (overconfident): P is inflated by kappa = (nu^2 / gate - r) / (S - r), so that the reading
  /// lies on the gate, and it is used (adaptive fading, Bar-Shalom).
  int lockout = 250;
  /// Observability monitor: information of the readings accumulated with this time constant
  /// (s), checked every `observability_check` updates; a direction is unseen when its
  /// information is below `observability_threshold` times the largest.
  double observability_window = 1.0;
  int observability_check = 100;
  double observability_threshold = 1e-9;
  /// Seconds over which a fading factor lambda applies once (per-step factor lambda^(dt/T)).
  double fading_period = 1.0;
  /// Smallest variance kept on the diagonal after an update (unit^2).
  double min_variance = 1e-18;
  /// Second-order terms (Hessians by finite differences of H through the loops):
  /// "auto" computes them while they matter, i.e. while 1/2 tr(Hess P Hess P) exceeds
  /// `second_order_threshold` times sigma^2 for some reading, and re-checks every
  /// `second_order_recheck` cycles otherwise; "on" always; "off" never (a plain EKF).
  enum class SecondOrder { Auto, On, Off } second_order = SecondOrder::Auto;
  double second_order_threshold = 0.01;
  int second_order_recheck = 50;
  /// Iterations of the measurement update while the second-order terms matter (iterated
  /// EKF: re-linearise through the loops at the updated estimate); 1: a plain update.
  /// The sliding-window smoother (type Smoother): Gauss-Newton passes per cycle over its window.
  int iterations = 3;
  /// Sliding-window smoother (type Smoother, sliding_window_smoother.hpp): the window holds the
  /// readings of the last `window` cycles (at least 1); older readings are folded into the
  /// arrival cost. Each cycle runs `iterations` Gauss-Newton passes over the window.
  int window = 20;
  /// Start-up batch (runtime/startup_batch.hpp): Gauss-Newton passes over the readings of the
  /// first `startup_batch` cycles, each re-linearised at the latest estimate, whose results
  /// replace the filter's mean and covariance; 0: off. A pass handles at most
  /// `startup_batch_per_cycle` stored cycles per control cycle (bounded work).
  int startup_batch = 0;
  int startup_batch_per_cycle = 100;
  /// Unscented Kalman filter (type Ukf): the scaled sigma points of Wan and van der Merwe,
  /// spread sqrt(c) with c = ukf_alpha^2 (n + ukf_kappa), weights from (alpha, beta, kappa).
  /// The defaults (1, 2, 0) give the cubature rule's points and mean weights plus the centre
  /// point's covariance weight beta = 2 (docs/estimation.md). When a sigma point has no model
  /// (its loop does not close), the whole set is redone with alpha halved, at most
  /// `ukf_retries` times (6: down to alpha / 64, i.e. 0.035 prior sigma for n = 5); then the
  /// readings still without a value are left out.
  double ukf_alpha = 1.0;
  double ukf_beta = 2.0;
  double ukf_kappa = 0.0;
  int ukf_retries = 6;
  /// Divergence of the estimate (runtime/divergence_monitor.hpp): over the last
  /// `divergence_window` cycles (0: off), the normalised innovations squared of the used
  /// readings summed against the 1 - divergence_probability quantile of chi^2 with as many
  /// degrees of freedom as readings; or a gate lock-out; or a feature whose readings arrive
  /// while its model loop has no physical solution, for the whole window. On a detection the
  /// estimate restarts around its mean with the prior covariance (Estimator::recover: a
  /// hand-over chain from its first stage; the start-up batch, where configured, starts again
  /// from there).
  int divergence_window = 0;
  double divergence_probability = 1e-6;
  /// Particle filter (type Particle, particle_filter.hpp): `particles` particles; systematic
  /// resampling when the effective sample size falls below `resample_ess` N; adaptive
  /// tempering: each stage takes the largest exponent of the likelihood that keeps the
  /// conditional ESS at `tempering_ess` N, at most `tempering_stages` stages (N evaluations of h
  /// each) per cycle, the rest of that cycle's likelihood left out; Liu-West kernel shrinkage
  /// with discount `liu_west_discount` after each resampling. `seed` seeds its random numbers
  /// (and the multi-hypothesis start's draws).
  int particles = 1000;
  double resample_ess = 0.5;
  double tempering_ess = 0.5;
  int tempering_stages = 1;
  double liu_west_discount = 0.98;
  std::uint64_t seed = 1;
  /// Multi-hypothesis start (type MultiHypothesis, multi_hypothesis_start.hpp): `hypotheses`
  /// unscented Kalman filters from stratified draws over the prior, each with covariance
  /// hypothesis_spread^2 P0 (0: Silverman's factor for `hypotheses` points in n dimensions).
  int hypotheses = 16;
  double hypothesis_spread = 0.0;
  /// Hand-over (hand_over_estimator.hpp): after `hand_over_after` seconds the estimator hands
  /// its mean and covariance to a new estimator of type `hand_over_to` (Ekf, Ukf or Smoother).
  bool hand_over = false;
  Type hand_over_to = Type::Ekf;
  double hand_over_after = 1.0;
  /// The covariance the second estimator starts from: the first's (false, `covariance:
  /// handed`) or the prior's, about the first's mean (true, `covariance: prior`): a first stage
  /// whose covariance is too small for its error (a hypothesis' UKF after a second of readings)
  /// then does not lock the second onto its error.
  bool hand_over_prior_covariance = false;
};

/// "ekf", "ukf", "particle", "multi_hypothesis" or "smoother".
inline const char* toString(EstimatorOptions::Type t) {
  switch (t) {
    case EstimatorOptions::Type::Ukf: return "ukf";
    case EstimatorOptions::Type::Particle: return "particle";
    case EstimatorOptions::Type::MultiHypothesis: return "multi_hypothesis";
    case EstimatorOptions::Type::Smoother: return "smoother";
    case EstimatorOptions::Type::Ekf: break;
  }
  return "ekf";
}

}  // namespace itasc
