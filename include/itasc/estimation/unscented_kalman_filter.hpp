#pragma once
// Unscented Kalman filter on the estimated uncertainty coordinates (issue 12; docs/estimation.md
// "Unscented Kalman filter"). The model equations are those of estimator.hpp:
//
//   process:      x[k+1] = x[k] + v dt + w,  w ~ N(0, Q dt);  fading P <- Lambda P Lambda
//                 (the EKF's time update, exactly: it is linear)
//   measurement:  z = h(x) + v,  v ~ N(0, R),  R = diag(sigma^2),  h through the loops
//
// Sigma points: the scaled unscented transform (Wan and van der Merwe, "The unscented Kalman
// filter for nonlinear estimation", 2000). With P = L L^T (Cholesky), c = alpha^2 (n + kappa),
//   X_0 = x,  X_{+-i} = x +- sqrt(c) L e_i                       (2n + 1 points)
//   W_0^m = 1 - n / c,  W_0^c = W_0^m + 1 - alpha^2 + beta,  W_i^m = W_i^c = 1 / (2c).
// Why these, with the defaults alpha = 1, beta = 2, kappa = 0: then W_0^m = 0 and every weight
// is non-negative, so the predicted covariances are sums of positive semi-definite terms (the
// popular alpha = 1e-3 puts W_0 near -1e6, and with readings 600 times more precise than the
// prior the covariances lose positive definiteness to cancellation). The points and mean
// weights are the third-degree cubature rule's (Arasaratnam and Haykin 2009): exact for the
// mean of any quadratic h (and of the cross covariance); beta = 2 adds the centre point's
// fourth-moment term, which makes the variance of a quadratic exact in one dimension. In n
// dimensions, for h = x^T A x + b^T x and M = L^T A L, the variance's curvature part is
// n sum M_ii^2 + (tr M)^2 against the true 2 sum_ij M_ij^2 (tested). Points lie sqrt(n) sigma
// out (2.2 sigma for fig3's 5 states), where the loops usually still close.
//
// Update: one joint update with all the readings of a cycle (one sigma-point set, 2n
// evaluations of h through the loops; sequential scalar updates would need a new set per
// reading). From the points Y_k = h(X_k):
//   zhat = sum W^m Y,  S = sum W^c (Y - zhat)(Y - zhat)^T + R,  C = sum W^c (X - x)(Y - zhat)^T
// Each reading is gated alone, as in the EKF: nu_j^2 / S_jj > gate rejects it, with the same
// lock-out recovery (P, C and S - R scaled by kappa so that the reading lies on the gate). The
// accepted readings A update jointly: K = C_A S_AA^-1, x += K nu_A, P -= K S_AA K^T; P is
// symmetrised, its diagonal clamped at min_variance and checked positive definite (Cholesky),
// otherwise the update is undone (update_rejected). nis = nu_A^T S_AA^-1 nu_A.
//
// A sigma point where h has no value (linearize returns false) or where a reading's prediction
// is not finite (the estimation stage gives NaN for the readings of a loop without a physical
// solution there): the whole set is redone with alpha halved (points closer to the mean), at
// most EstimatorOptions::ukf_retries times (spread_reductions). If the last set still lacks
// some readings' values, those readings are left out (skipped) and the others update; if h
// had no value at all at some point, or no reading is left, the update is skipped
// (sigma_points_failed) and its readings count as skipped.
//
// Not in the UKF: the second-order terms and iterations of the EKF (the sigma points carry
// the curvature; secondOrderRatio() is 0) and the observability monitor (no unseen directions
// reported). Construction allocates; predict, correct and restart neither allocate nor throw.

#include <vector>

#include "itasc/estimation/estimator.hpp"

namespace itasc {

class UnscentedKalmanFilter final : public Estimator {
 public:
  /// As ExtendedKalmanFilter's. Throws std::invalid_argument on bad sizes or values (alpha
  /// not in (0, 1], beta < 0, kappa < 0, retries < 0).
  UnscentedKalmanFilter(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                        const Eigen::VectorXd& fading_factor, const Eigen::VectorXd& process_noise,
                        int max_measurements, const EstimatorOptions& options);

  void predict(double dt, const Eigen::VectorXd& velocity) override;
  /// h is linearised first at the mean (m holds zhat and H there on return), then evaluated
  /// (MeasurementFunction::evaluate, zhat only) at the 2n other sigma points.
  EstimatorReport correct(MeasurementFunction& h, LinearizedMeasurements& m) override;
  double secondOrderRatio() const override { return 0.0; }
  const Eigen::MatrixXd& unseenDirections(int& count) const override {
    count = 0;
    return unseen_;
  }
  const Eigen::VectorXd& mean() const override { return x_; }
  const Eigen::MatrixXd& covariance() const override { return P_; }
  void reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) override;
  bool restart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) override;
  const char* name() const override { return "ukf"; }
  bool evaluatesAwayFromMean() const override { return true; }

  /// Of the last correct() that evaluated a sigma-point set, over the readings it used and
  /// gated (the other rows are 0): the predicted readings sum W^m Y, the innovation covariance
  /// S (R included) and the cross covariance C (n x m). For tests.
  const Eigen::VectorXd& predictedReadings() const { return zbar_; }
  const Eigen::MatrixXd& innovationCovariance() const { return S_; }
  const Eigen::MatrixXd& crossCovariance() const { return C_; }

 private:
  /// The 2n points around x_ at spread factor alpha into X_, h at each into Y_ (column 0: the
  /// mean's, already there); false if h has no value at some point.
  bool evaluateSigmaPoints(MeasurementFunction& h, LinearizedMeasurements& m, double alpha);

  EstimatorOptions opt_;
  Eigen::VectorXd x_, x_prior_, fading_, q_, lambda_, zbar_, zhat0_, nuA_, tmp_;
  Eigen::MatrixXd P_, P_prior_, P_sym_, L_, X_, Y_, S_, C_, SA_, H0_, unseen_, work_;
  Eigen::VectorXi candidate_;  // per reading: valid, finite and predicted at the mean
  Eigen::VectorXi used_;       // indices of the accepted readings, in order
  Eigen::VectorXi no_value_;   // per reading: no finite prediction at some point of the last set
  bool h_answered_ = true;     // h had a value (possibly NaN readings) at every point of the last set
  std::vector<int> consecutive_gated_;
  double last_dt_ = -1.0;
};

}  // namespace itasc
