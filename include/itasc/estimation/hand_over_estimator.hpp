#pragma once
// Hand-over between estimators (issue 12, item 5; docs/estimation.md "Hand-over"): a first
// estimator (a particle filter, a multi-hypothesis start) runs for `after` seconds of time
// updates; then, at the end of the time update in which that time is reached, the second
// (an EKF, a UKF or the sliding-window smoother, built at configuration time) restarts from the
// first's mean and covariance (or, `covariance: prior`, the first's mean and the prior's
// covariance) and runs from there on. If that covariance is not positive definite, the first keeps running
// and the hand-over is tried again at the next time update. The first is no longer updated
// after the hand-over. reset() goes back to the first. No allocation or exception in the cycle.

#include <algorithm>
#include <memory>
#include <string>

#include "itasc/estimation/estimator.hpp"

namespace itasc {

class HandOverEstimator final : public Estimator {
 public:
  /// Takes both estimators (of the same state size); `after` > 0 seconds. With
  /// `prior_covariance`, the second restarts from the first's mean and the prior's covariance
  /// (the second's at construction, then the one given to reset() or recover()) instead of the
  /// first's covariance. Throws std::invalid_argument on null estimators, different sizes or a
  /// bad time.
  HandOverEstimator(std::unique_ptr<Estimator> first, std::unique_ptr<Estimator> second, double after,
                    bool prior_covariance = false);

  void predict(double dt, const Eigen::VectorXd& velocity) override;
  EstimatorReport correct(MeasurementFunction& h, LinearizedMeasurements& m) override;
  double secondOrderRatio() const override { return active_->secondOrderRatio(); }
  const Eigen::MatrixXd& unseenDirections(int& count) const override { return active_->unseenDirections(count); }
  const Eigen::VectorXd& mean() const override { return active_->mean(); }
  const Eigen::MatrixXd& covariance() const override { return active_->covariance(); }
  /// Configuration time: the first estimator from this prior, the hand-over ahead again.
  void reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) override;
  /// In the cycle: restarts the active estimator.
  bool restart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) override;
  /// In the cycle, a diverged estimate: the first estimator from this prior, then the
  /// hand-over again `after` seconds later (the first stage is the recovery's global search).
  /// False, and the active estimator kept, if the first refuses the prior.
  bool recover(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) override;
  /// "first+second", e.g. "particle+ekf".
  const char* name() const override { return name_.c_str(); }
  bool evaluatesAwayFromMean() const override { return active_->evaluatesAwayFromMean(); }
  bool innovationsChiSquared() const override { return active_->innovationsChiSquared(); }
  bool locksOutGating() const override { return active_->locksOutGating(); }
  bool mayEvaluateAwayFromMean() const override {
    return first_->mayEvaluateAwayFromMean() || second_->mayEvaluateAwayFromMean();
  }

  int windowSlots() const override { return std::max(first_->windowSlots(), second_->windowSlots()); }

  bool handedOver() const { return active_ == second_.get(); }
  /// Seconds of time updates so far, and the time of the last hand-over (-1 before it).
  double elapsed() const { return elapsed_; }
  double handOverTime() const { return hand_over_time_; }
  const Estimator& first() const { return *first_; }
  const Estimator& second() const { return *second_; }
  Estimator& first() { return *first_; }
  Estimator& second() { return *second_; }

 private:
  std::unique_ptr<Estimator> first_, second_;
  Estimator* active_;
  double after_, elapsed_ = 0.0, hand_over_time_ = -1.0;
  double stage_from_ = 0.0;  // elapsed_ at which the first stage (re)started
  bool handed_this_cycle_ = false;
  bool prior_covariance_ = false;
  Eigen::MatrixXd prior_;  // the prior's covariance (prior_covariance_)
  std::string name_;
};

}  // namespace itasc
