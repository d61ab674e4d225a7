#pragma once
// The estimator a task asks for (estimator.type, docs/task-file.md): one place that maps the
// options to a concrete filter behind the Estimator interface.

#include <memory>

#include "itasc/estimation/estimator.hpp"

namespace itasc {

/// Configuration time: the estimator of `options.type` (ExtendedKalmanFilter,
/// UnscentedKalmanFilter, ParticleFilter, MultiHypothesisStart or
/// SlidingWindowSmoother), wrapped in a
/// HandOverEstimator to a second one of type `options.hand_over_to` if `options.hand_over`, with prior (mean, covariance), per-state fading factors and
/// process noise (unit/sqrt(s)), for up to `max_measurements` readings per cycle. Throws
/// std::invalid_argument on bad sizes or values.
std::unique_ptr<Estimator> makeEstimator(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                                         const Eigen::VectorXd& fading_factor, const Eigen::VectorXd& process_noise,
                                         int max_measurements, const EstimatorOptions& options);

}  // namespace itasc
