#pragma once
// Configuration-time checks shared by the Gaussian estimators (EKF, UKF, sliding-window
// smoother): their prior and options, before anything is allocated.

#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "itasc/estimation/estimator_options.hpp"

namespace itasc {

/// The sizes of mean, covariance, fading factors (each >= 1) and process noise agree;
/// fading_period and gate are positive. Throws std::invalid_argument, naming `who` for a size
/// mismatch.
inline void checkGaussianPrior(const char* who, const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                               const Eigen::VectorXd& fading_factor, const Eigen::VectorXd& process_noise,
                               const EstimatorOptions& options) {
  const Eigen::Index n = mean.size();
  if (covariance.rows() != n || covariance.cols() != n || fading_factor.size() != n || process_noise.size() != n)
    throw std::invalid_argument(std::string(who) + ": sizes of mean, covariance, fading and noise differ");
  if (!(fading_factor.array() >= 1.0).all()) throw std::invalid_argument("fading factors must be >= 1");
  if (!(options.fading_period > 0)) throw std::invalid_argument("fading_period must be positive");
  if (!(options.gate > 0)) throw std::invalid_argument("gate must be positive");
}

}  // namespace itasc
