#pragma once
// A multi-hypothesis start (issue 12, item 6; docs/estimation.md "Multi-hypothesis start"):
// M unscented Kalman filters (unscented_kalman_filter.hpp) started from hypotheses drawn over
// the prior N(x0, P0), each refined on the readings, the best kept by its posterior weight.
//
// Hypotheses: with P0 = L L^T and a spread c in (0, 1), hypothesis 0 starts at x0 (the task
// file's estimate) and hypothesis i > 0 at x0 + sqrt(1 - c^2) L e_i, e_i ~ N(0, I) (seeded
// draws), each with covariance c^2 P0: the equally weighted mixture has the prior's mean and
// covariance (in expectation). The default c is Silverman's kernel factor
// (4 / (n + 2))^(1 / (n + 4)) M^(-1 / (n + 4)), at most 0.9.
//
// Weights: log w_i accumulates each hypothesis' innovation log-likelihood (the prediction
// error decomposition), -1/2 sum_j (nu_j^2 / S_jj + log S_jj) over the readings it predicts (used
// or gated by its own gate, so that gating does not shelter a wrong hypothesis; the readings of
// a cycle taken as independent, S_jj from its sigma points). A hypothesis whose loop of a
// reading to use does not close at its mean has likelihood 0 and is dropped, as is one whose
// weight falls below e^-30 of the best's; the best is never dropped.
//
// The estimate reported (mean, covariance, report) is the best hypothesis' (largest weight),
// so that the controller follows one consistent hypothesis, not a mixture mean between two. As
// the first stage of a hand-over (estimator.hand_over) the best hypothesis' mean and
// covariance start the next estimator. Construction allocates; predict, correct and restart
// neither allocate nor throw. Work per cycle: at most M (2n + 1) evaluations of h.

#include <memory>
#include <vector>

#include "itasc/estimation/random.hpp"
#include "itasc/estimation/unscented_kalman_filter.hpp"

namespace itasc {

class MultiHypothesisStart final : public Estimator {
 public:
  /// As UnscentedKalmanFilter's, with options.hypotheses (2 to 256), hypothesis_spread (0: the
  /// default; else in (0, 1)) and seed. Throws std::invalid_argument on bad sizes or values.
  MultiHypothesisStart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                       const Eigen::VectorXd& fading_factor, const Eigen::VectorXd& process_noise, int max_measurements,
                       const EstimatorOptions& options);

  void predict(double dt, const Eigen::VectorXd& velocity) override;
  EstimatorReport correct(MeasurementFunction& h, LinearizedMeasurements& m) override;
  double secondOrderRatio() const override { return 0.0; }
  const Eigen::MatrixXd& unseenDirections(int& count) const override {
    count = 0;
    return unseen_;
  }
  const Eigen::VectorXd& mean() const override { return members_[best_]->mean(); }
  const Eigen::MatrixXd& covariance() const override { return members_[best_]->covariance(); }
  void reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) override;
  bool restart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) override;
  const char* name() const override { return "multi_hypothesis"; }
  bool evaluatesAwayFromMean() const override { return true; }
  bool innovationsChiSquared() const override { return false; }

  int size() const { return static_cast<int>(members_.size()); }
  int best() const { return static_cast<int>(best_); }
  int alive() const;
  double spread() const { return spread_; }
  const UnscentedKalmanFilter& hypothesis(int i) const { return *members_[static_cast<std::size_t>(i)]; }
  /// log w_i - max_k log w_k (-inf: dropped).
  double logWeight(int i) const { return logw_[i]; }

 private:
  bool draw(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance);

  EstimatorOptions opt_;
  RandomStream rng_;
  std::vector<std::unique_ptr<UnscentedKalmanFilter>> members_;
  std::vector<EstimatorReport> reports_;
  Eigen::VectorXd logw_, x_, e_, zhat0_;
  Eigen::MatrixXd L_, P_, H0_, unseen_;
  std::size_t best_ = 0;
  double spread_ = 0.5;
};

}  // namespace itasc
