#include "itasc/estimation/hand_over_estimator.hpp"

#include <cmath>
#include <stdexcept>

namespace itasc {

HandOverEstimator::HandOverEstimator(std::unique_ptr<Estimator> first, std::unique_ptr<Estimator> second, double after,
                                     bool prior_covariance)
    : first_(std::move(first)), second_(std::move(second)), active_(first_.get()), after_(after),
      prior_covariance_(prior_covariance) {
  if (!first_ || !second_) throw std::invalid_argument("HandOverEstimator: two estimators needed");
  if (first_->mean().size() != second_->mean().size())
    throw std::invalid_argument("HandOverEstimator: the estimators' state sizes differ");
  if (!(after > 0) || !std::isfinite(after)) throw std::invalid_argument("hand_over.after must be positive");
  name_ = std::string(first_->name()) + "+" + second_->name();
  prior_ = second_->covariance();  // built from the prior
}

void HandOverEstimator::predict(double dt, const Eigen::VectorXd& velocity) {
  active_->predict(dt, velocity);
  if (!(dt > 0) || !std::isfinite(dt)) return;
  elapsed_ += dt;
  if (active_ == first_.get() && elapsed_ - stage_from_ >= after_ - 1e-9 * dt) {
    if (second_->restart(first_->mean(), prior_covariance_ ? prior_ : first_->covariance())) {
      active_ = second_.get();
      hand_over_time_ = elapsed_;
      handed_this_cycle_ = true;
    }
  }
}

EstimatorReport HandOverEstimator::correct(MeasurementFunction& h, LinearizedMeasurements& m) {
  EstimatorReport rep = active_->correct(h, m);
  rep.handed_over = handed_this_cycle_;
  handed_this_cycle_ = false;
  return rep;
}

void HandOverEstimator::reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  first_->reset(mean, covariance);
  second_->reset(mean, covariance);
  prior_ = covariance;
  active_ = first_.get();
  elapsed_ = 0.0;
  stage_from_ = 0.0;
  hand_over_time_ = -1.0;
  handed_this_cycle_ = false;
}

bool HandOverEstimator::restart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  return active_->restart(mean, covariance);
}

bool HandOverEstimator::recover(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  if (!first_->restart(mean, covariance)) return false;
  if (covariance.rows() == prior_.rows() && covariance.cols() == prior_.cols()) prior_ = covariance;  // no allocation
  active_ = first_.get();
  stage_from_ = elapsed_;
  handed_this_cycle_ = false;
  return true;
}

}  // namespace itasc
