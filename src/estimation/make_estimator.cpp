#include "itasc/estimation/make_estimator.hpp"

#include "itasc/estimation/hand_over_estimator.hpp"
#include "itasc/estimation/multi_hypothesis_start.hpp"
#include "itasc/estimation/particle_filter.hpp"
#include "itasc/estimation/sliding_window_smoother.hpp"
#include "itasc/estimation/unscented_kalman_filter.hpp"

namespace itasc {

namespace {

std::unique_ptr<Estimator> makeOne(EstimatorOptions::Type type, const Eigen::VectorXd& mean,
                                   const Eigen::MatrixXd& covariance, const Eigen::VectorXd& fading_factor,
                                   const Eigen::VectorXd& process_noise, int max_measurements,
                                   const EstimatorOptions& options) {
  switch (type) {
    case EstimatorOptions::Type::Ukf:
      return std::make_unique<UnscentedKalmanFilter>(mean, covariance, fading_factor, process_noise, max_measurements,
                                                     options);
    case EstimatorOptions::Type::Particle:
      return std::make_unique<ParticleFilter>(mean, covariance, fading_factor, process_noise, max_measurements, options);
    case EstimatorOptions::Type::MultiHypothesis:
      return std::make_unique<MultiHypothesisStart>(mean, covariance, fading_factor, process_noise, max_measurements,
                                                    options);
    case EstimatorOptions::Type::Smoother:
      return std::make_unique<SlidingWindowSmoother>(mean, covariance, fading_factor, process_noise, max_measurements,
                                                     options);
    case EstimatorOptions::Type::Ekf:
      break;
  }
  return std::make_unique<ExtendedKalmanFilter>(mean, covariance, fading_factor, process_noise, max_measurements,
                                                options);
}

}  // namespace

std::unique_ptr<Estimator> makeEstimator(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                                         const Eigen::VectorXd& fading_factor, const Eigen::VectorXd& process_noise,
                                         int max_measurements, const EstimatorOptions& options) {
  auto first = makeOne(options.type, mean, covariance, fading_factor, process_noise, max_measurements, options);
  if (!options.hand_over) return first;
  if (options.hand_over_to != EstimatorOptions::Type::Ekf && options.hand_over_to != EstimatorOptions::Type::Ukf &&
      options.hand_over_to != EstimatorOptions::Type::Smoother)
    throw std::invalid_argument("hand_over.to must be ekf, ukf or smoother");
  auto second = makeOne(options.hand_over_to, mean, covariance, fading_factor, process_noise, max_measurements, options);
  return std::make_unique<HandOverEstimator>(std::move(first), std::move(second), options.hand_over_after,
                                             options.hand_over_prior_covariance);
}

}  // namespace itasc
