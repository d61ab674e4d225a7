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
// The runtime makes chi_f consistent with (q, x) before and after correct(), so an
// implementation only sees (z, zhat, H): an iterated EKF, a UKF or a particle filter can
// implement the same interface. No method allocates or throws after construction.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Cholesky>

namespace itasc {

struct EstimatorReport {
  int used = 0;              ///< measurements that updated the estimate
  int skipped = 0;           ///< no reading (NaN, Inf, out of range)
  int gated = 0;             ///< rejected by the Mahalanobis gate (outliers)
  bool update_rejected = false;  ///< P would not stay finite and positive definite: update undone
  bool loop_failed = false;      ///< the consistency step failed before or after the update
  bool startup_batch = false;    ///< a start-up batch pass ended: its result replaced the estimate
  int lockout_recoveries = 0;    ///< readings accepted after gate lock-out, with P inflated
  /// Observability monitor: bit k set if state k takes part (|component| > 0.3) in a direction
  /// of the state space about which the readings of the last `observability_window` seconds
  /// carried no information (a laser kept still sees one combination only).
  std::uint64_t unobservable = 0;
  double nis = 0.0;          ///< sum of normalised innovations squared of the used measurements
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

struct EstimatorOptions {
  /// Mahalanobis gate on each scalar innovation: rejected if nu^2 / S > gate (default 16,
  /// i.e. 4 sigma; a consistent filter rejects 6e-5 of good readings).
  double gate = 16.0;
  /// Gate lock-out: after this many consecutive gated readings of one measurement the filter,
  /// not the sensor, is taken to be wrong (overconfident): P is inflated by nu^2 / (gate S)
  /// so that the reading lies on the gate, and it is used (adaptive fading, Bar-Shalom).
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
};

class Estimator {
 public:
  virtual ~Estimator() = default;
  /// Time update over dt seconds with the known velocities v of the state (size n).
  virtual void predict(double dt, const Eigen::VectorXd& velocity) = 0;
  /// Measurement update with the readings whose `valid` entry is non-zero.
  virtual EstimatorReport correct(const LinearizedMeasurements& m) = 0;
  /// max_j 1/2 tr(Hess_j P Hess_j P) / sigma_j^2 of the last update with Hessians (0 if none).
  virtual double secondOrderRatio() const = 0;
  /// Directions without information at the last observability check (columns, unit norm).
  virtual const Eigen::MatrixXd& unseenDirections(int& count) const = 0;
  virtual const Eigen::VectorXd& mean() const = 0;
  virtual const Eigen::MatrixXd& covariance() const = 0;
  virtual void reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) = 0;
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
  EstimatorReport correct(const LinearizedMeasurements& m) override;
  double secondOrderRatio() const override { return second_order_ratio_; }
  const Eigen::MatrixXd& unseenDirections(int& count) const override {
    count = unseen_count_;
    return unseen_;
  }
  const Eigen::VectorXd& mean() const override { return x_; }
  const Eigen::MatrixXd& covariance() const override { return P_; }
  void reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) override;
  /// The same in the cycle (no allocation, no exception): false, and the state kept, if the
  /// covariance is not finite and positive definite or a size differs.
  bool restart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance);
  const EstimatorOptions& options() const { return opt_; }

 private:
  template <int N>
  EstimatorReport correctSized(const LinearizedMeasurements& m);  ///< correct() at state size N

  Eigen::VectorXd x_, x_prior_, fading_, q_, dx_, k_, h_, ph_, lambda_;
  Eigen::MatrixXd P_, P_prior_, tmp_, HP_;
  double second_order_ratio_ = 0.0;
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
