#pragma once
// Estimation of the uncertainty coordinates (paper section V, eq. 26-28; MATH.md "Estimation").
//
// State x: the estimated uncertainty coordinates (a subset of chi_u), covariance P.
//   process:      x[k+1] = x[k] + v dt + w,   w ~ N(0, Q dt),  Q = diag(process_noise^2)
//                 (v: known velocities of moving objects, zero for constant ones, eq. 27)
//   fading:       P <- Lambda P Lambda with Lambda = diag(sqrt(lambda_g^(dt / fading_period))):
//                 each fading group's block grows by lambda_g per `fading_period` seconds
//                 (default 1 s), whatever the cycle time (see docs/estimation.md).
//   measurement:  z = S chi_f(q, chi_u) + v,  v ~ N(0, R), R = diag(sigma^2);
//                 linearised H = dz/dx = S J_vkc^-1 J_u = -S J_f^-1 J_u at loop closure.
//   second order: while the estimate is uncertain, the laser distances are strongly curved
//                 functions of chi_u (a barrel's position seen along one beam: a banana-shaped
//                 posterior). The Gaussian second-order filter (Bar-Shalom, Li & Kirubarajan,
//                 "Estimation with Applications to Tracking and Navigation", sec. 10.3.3) adds
//                 the Hessian terms zhat += 1/2 tr(Hess P), S += 1/2 tr(Hess P Hess P); without
//                 them the EKF takes successive near-identical readings for independent
//                 information along a turning H and becomes overconfident.
//
// An estimator sees the measurement equation z = h(x) + v through a MeasurementFunction: it
// may evaluate h, H and the Hessians at any x, as often as it needs in a cycle (the EKF at its
// mean, and again at each iterate of the iterated update; a UKF at its sigma points; a
// smoother over a window). Estimators implementing the interface: ExtendedKalmanFilter
// (below), UnscentedKalmanFilter (unscented_kalman_filter.hpp), ParticleFilter
// (particle_filter.hpp), MultiHypothesisStart (multi_hypothesis_start.hpp),
// SlidingWindowSmoother (sliding_window_smoother.hpp) and the hand-over
// chain HandOverEstimator (hand_over_estimator.hpp); makeEstimator
// (make_estimator.hpp) builds the one `estimator.type` names. The runtime implements it through the position loops
// (task/measurement_model.hpp) and makes chi_f consistent with (q, x) before and after
// correct(). No method allocates or throws after construction.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Cholesky>

#include "itasc/estimation/estimator_options.hpp"

namespace itasc {

struct EstimatorReport {
  int used = 0;              ///< measurements that updated the estimate
  int skipped = 0;           ///< no reading (NaN, Inf, out of range)
  int gated = 0;             ///< rejected by the Mahalanobis gate (outliers)
  bool update_rejected = false;  ///< P would not stay finite and positive definite: update undone
  bool loop_failed = false;      ///< the consistency step failed before or after the update
  bool startup_batch = false;    ///< a start-up batch pass ended: its result replaced the estimate
  int lockout_recoveries = 0;    ///< readings accepted after gate lock-out, with P inflated
  /// UKF: sigma-point sets redone with a smaller spread (a point's loop did not close), and
  /// whether no set could be evaluated (the update skipped, its readings counted as skipped).
  int spread_reductions = 0;
  bool sigma_points_failed = false;
  /// Observability monitor: bit k set if state k takes part (|component| > 0.3) in a direction
  /// of the state space about which the readings of the last `observability_window` seconds
  /// carried no information (a laser kept still sees one combination only).
  std::uint64_t unobservable = 0;
  double nis = 0.0;          ///< sum of normalised innovations squared of the used measurements
  /// The estimate diverged and was restarted (EstimationStage: DivergenceMonitor's cause, as
  /// an int: 0 none, 1 innovations, 2 gate lock-out, 3 loops at the estimate).
  int divergence = 0;
  /// Particle filter: effective sample size after the update (1 / sum w^2, of `particles`),
  /// the exponent of this cycle's likelihood taken (1: all of it; below 1: tempered, the rest
  /// left out), and resampling steps in the cycle.
  double ess = 0.0;
  double tempering = 0.0;
  int resampled = 0;
  /// Multi-hypothesis start: hypotheses still alive after the update.
  int hypotheses = 0;
  /// Hand-over: the estimator handed over to its successor in this cycle's time update.
  bool handed_over = false;
};

/// The measurement model linearised at the current estimate, for m scalar readings.
struct LinearizedMeasurements {
  Eigen::VectorXd z;      ///< readings (m)
  Eigen::VectorXd zhat;   ///< predictions h(x) (m)
  Eigen::MatrixXd H;      ///< dz/dx (m x n)
  Eigen::VectorXd sigma;  ///< noise standard deviations (m)
  Eigen::VectorXi valid;  ///< non-zero: a reading to use
  Eigen::MatrixXd hessian;  ///< (m n) x n: rows [j n, (j+1) n) hold d2 z_j / dx2
  bool has_hessian = false;
  /// Iterated update (Gauss-Newton on the MAP): zhat, H, hessian were evaluated at x_lin, not
  /// at the prior mean; the update restarts from the prior of the first correct() of this cycle.
  bool relinearized = false;
  Eigen::VectorXd x_lin;

  void resize(int m, int n) {
    z.setZero(m);
    zhat.setZero(m);
    H.setZero(m, n);
    sigma.setZero(m);
    valid.setZero(m);
    hessian.setZero(static_cast<Eigen::Index>(m) * n, n);
    x_lin.setZero(n);
  }
};

/// The measurement equation as an estimator sees it: h(x), dh/dx and d2h/dx2 at a state x.
class MeasurementFunction {
 public:
  virtual ~MeasurementFunction() = default;
  /// At state x: out.zhat = h(x), out.H = dh/dx and, if `second_order`, out.hessian (z, sigma
  /// and valid are left as they are). False where h has no value at x (the model's loop does
  /// not close there); out is then unspecified. No allocation, no exceptions.
  virtual bool linearize(const Eigen::VectorXd& x, bool second_order, LinearizedMeasurements& out) = 0;
  /// out.zhat = h(x) only (out.H unspecified): for an estimator that needs no derivatives
  /// there (a UKF's sigma points). By default linearize(x, false, out).
  virtual bool evaluate(const Eigen::VectorXd& x, LinearizedMeasurements& out) { return linearize(x, false, out); }

  /// Windowed estimators (the sliding-window smoother, sliding_window_smoother.hpp): keeps, in
  /// history slot `slot` (0 .. Estimator::windowSlots() - 1), what this cycle's readings need
  /// to be evaluated again in a later cycle (the robot's pose, each loop's chi_f as its warm
  /// start). False if the function keeps no history. No allocation, no exceptions.
  virtual bool keep(int slot) {
    (void)slot;
    return false;
  }
  /// out.zhat and out.H of the readings kept in `slot`, at state x (the loops of that cycle's
  /// pose closed at x, warm started from the slot's last solution, which this updates). A
  /// reading whose loop has no physical solution at x has zhat NaN; false if none has a value.
  /// No allocation, no exceptions.
  virtual bool linearizeKept(int slot, const Eigen::VectorXd& x, LinearizedMeasurements& out) {
    (void)slot;
    (void)x;
    (void)out;
    return false;
  }
};

class Estimator {
 public:
  virtual ~Estimator() = default;
  /// Time update over dt seconds with the known velocities v of the state (size n).
  virtual void predict(double dt, const Eigen::VectorXd& velocity) = 0;
  /// Measurement update with the readings m.z whose m.valid entry is non-zero (m.sigma: their
  /// noise), evaluating the model h where the method needs it; m holds the last linearisation
  /// on return.
  virtual EstimatorReport correct(MeasurementFunction& h, LinearizedMeasurements& m) = 0;
  /// max_j 1/2 tr(Hess_j P Hess_j P) / sigma_j^2 of the last update with Hessians (0 if none).
  virtual double secondOrderRatio() const = 0;
  /// Directions without information at the last observability check (columns, unit norm).
  virtual const Eigen::MatrixXd& unseenDirections(int& count) const = 0;
  virtual const Eigen::VectorXd& mean() const = 0;
  virtual const Eigen::MatrixXd& covariance() const = 0;
  /// Configuration time: restarts from another prior of the same size. Throws
  /// std::invalid_argument if the mean is not finite or the covariance not positive definite.
  virtual void reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) = 0;
  /// The same in the cycle (no allocation, no exception): false, and the state kept, if the
  /// covariance is not finite and positive definite or a size differs.
  virtual bool restart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) = 0;
  /// A diverged estimate started again from this prior, in the cycle (no allocation, no
  /// exception; the DivergenceMonitor's recovery): restart() by default; a hand-over chain goes
  /// back to its first stage (a multi-hypothesis start, a particle filter) and hands over again.
  virtual bool recover(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) { return restart(mean, covariance); }
  /// True where the report's NIS of a consistent estimator follows chi^2 with as many degrees
  /// of freedom as readings used (a Kalman filter's innovations): what the DivergenceMonitor
  /// tests. False for a global search (hypotheses, particles), whose spread is the search's.
  virtual bool innovationsChiSquared() const { return true; }
  /// True where the estimator ends a run of gated readings itself (the Kalman filters' gate
  /// lock-out, EstimatorOptions::lockout); where false (the smoother), the DivergenceMonitor
  /// tests the fraction of readings gated instead.
  virtual bool locksOutGating() const { return true; }
  /// "ekf", "ukf", "particle", "multi_hypothesis": the estimator.type that builds this
  /// estimator ("particle+ekf" for a hand-over chain).
  virtual const char* name() const = 0;
  /// True while correct() evaluates h away from the mean it reported (sigma points, particles,
  /// hypotheses; MeasurementFunction::evaluate, or linearize after the first call): the runtime
  /// evaluates those on scratch loops and leaves the cycle's loops at the mean.
  virtual bool evaluatesAwayFromMean() const { return false; }
  /// True if it may ever do so (configuration: the runtime allocates its scratch loops).
  virtual bool mayEvaluateAwayFromMean() const { return evaluatesAwayFromMean(); }
  /// History slots the estimator asks its MeasurementFunction to keep (keep, linearizeKept):
  /// 0 for a filter, the window length for the smoother (configuration: the runtime allocates
  /// them once).
  virtual int windowSlots() const { return 0; }
};

/// Extended Kalman filter with fading memory, Joseph-form update, gating and a
/// positive-definiteness check after every update (rejected updates keep the prior).
class ExtendedKalmanFilter final : public Estimator {
 public:
  /// `fading_factor[i]` is lambda of the group of state i (1: no fading); `process_noise[i]`
  /// in unit/sqrt(s). Throws std::invalid_argument on bad sizes or values.
  ExtendedKalmanFilter(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                       const Eigen::VectorXd& fading_factor, const Eigen::VectorXd& process_noise,
                       int max_measurements, const EstimatorOptions& options);

  void predict(double dt, const Eigen::VectorXd& velocity) override;
  /// The update with its policy: h linearised at the mean, with the second-order terms while
  /// they matter (EstimatorOptions::second_order); while 1/2 tr(Hess P Hess P) stays above the
  /// threshold, iterated (up to `iterations` linearisations): h linearised again at the new
  /// mean (m.relinearized, m.x_lin) and the update redone from this cycle's prior, until the
  /// mean moves less than 1e-10, h has no value there, or no reading was used.
  EstimatorReport correct(MeasurementFunction& h, LinearizedMeasurements& m) override;
  /// One update with a finished linearisation m (zhat, H and, with m.has_hessian, the Hessians).
  EstimatorReport correct(const LinearizedMeasurements& m);
  double secondOrderRatio() const override { return second_order_ratio_; }
  const Eigen::MatrixXd& unseenDirections(int& count) const override {
    count = unseen_count_;
    return unseen_;
  }
  const Eigen::VectorXd& mean() const override { return x_; }
  const Eigen::MatrixXd& covariance() const override { return P_; }
  void reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) override;
  bool restart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) override;
  const char* name() const override { return "ekf"; }
  const EstimatorOptions& options() const { return opt_; }

 private:
  template <int N>
  EstimatorReport correctSized(const LinearizedMeasurements& m);  ///< correct() at state size N

  Eigen::VectorXd x_, x_prior_, fading_, q_, dx_, k_, h_, ph_, lambda_;
  Eigen::MatrixXd P_, P_prior_, tmp_, HP_;
  double second_order_ratio_ = 0.0;
  int cycles_since_hessian_ = 1 << 30;
  std::vector<int> consecutive_gated_;
  Eigen::MatrixXd information_, unseen_, info_work_, info_vectors_;
  Eigen::VectorXd info_values_;
  int updates_since_check_ = 0, unseen_count_ = 0;
  std::uint64_t unobservable_ = 0;
  double info_decay_ = 1.0;
  EstimatorOptions opt_;
  double last_dt_ = -1.0;
};

}  // namespace itasc
