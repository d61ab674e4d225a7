#pragma once
// Options of the estimators (estimator.hpp) and of the start-up batch, in the estimation
// layer: the task model holds one.

namespace itasc {

struct EstimatorOptions {
  /// Which estimator (estimation/make_estimator.hpp): the extended Kalman filter of the paper,
  /// or the unscented Kalman filter (unscented_kalman_filter.hpp).
  enum class Type { Ekf, Ukf } type = Type::Ekf;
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
  int iterations = 3;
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
  /// estimate restarts around its mean with the prior covariance (the start-up batch, where
  /// configured, starts again from there).
  int divergence_window = 0;
  double divergence_probability = 1e-6;
};

/// "ekf" or "ukf".
inline const char* toString(EstimatorOptions::Type t) { return t == EstimatorOptions::Type::Ukf ? "ukf" : "ekf"; }

}  // namespace itasc
