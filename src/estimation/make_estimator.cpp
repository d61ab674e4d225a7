#include "itasc/estimation/make_estimator.hpp"

#include "itasc/estimation/unscented_kalman_filter.hpp"

namespace itasc {

std::unique_ptr<Estimator> makeEstimator(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                                         const Eigen::VectorXd& fading_factor, const Eigen::VectorXd& process_noise,
                                         int max_measurements, const EstimatorOptions& options) {
  switch (options.type) {
    case EstimatorOptions::Type::Ukf:
      return std::make_unique<UnscentedKalmanFilter>(mean, covariance, fading_factor, process_noise, max_measurements,
                                                     options);
    case EstimatorOptions::Type::Ekf:
      break;
  }
  return std::make_unique<ExtendedKalmanFilter>(mean, covariance, fading_factor, process_noise, max_measurements,
                                                options);
}

}  // namespace itasc
