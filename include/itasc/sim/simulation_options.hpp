#pragma once
// Options of the simulator (section VI): time step, duration, noise seed, encoders.

#include <cstdint>
#include <vector>

namespace itasc {

struct EncoderOptions {
  double resolution = 0.0;  ///< quantisation step (rad or m); 0: none
  double noise = 0.0;       ///< standard deviation of additive noise (rad or m); 0: none
};

/// A sensor fault injected into the readings the controller receives (hardening tests), or
/// (EstimateOffset) a wrong estimate forced on the controller's estimator once, at `from`: its
/// mean of uncertainty coordinate `coordinate` moved by `magnitude`, its covariance kept.
struct SensorFault {
  enum class Kind { Dropout, Outlier, NotANumber, Infinity, Stop, EstimateOffset };
  Kind kind = Kind::Dropout;
  int measurement = -1;  ///< index into task.measurements
  int coordinate = -1;   ///< EstimateOffset: index into task.uncertainty (an estimated one)
  double from = 0.0;     ///< s
  double to = 1e300;     ///< s (Stop: ignored, the readings never come back)
  double magnitude = 0.05;  ///< Outlier: added to the reading (m); EstimateOffset: to the estimate (its unit)
};

struct SimulationOptions {
  double dt = 1e-3;        ///< control period and integration step (s)
  double duration = 16.0;  ///< simulated time (s)
  std::uint64_t seed = 1;  ///< seeds every noise source
  EncoderOptions encoder;  ///< the experiment's robot: q from encoders (section VI)
  double log_rate = 0.0;   ///< rows of log.csv per simulated second (first cycle of each period); 0: every cycle
  bool measurement_noise = true;  ///< false: exact laser readings (tests)
  std::vector<SensorFault> faults;
};

}  // namespace itasc
