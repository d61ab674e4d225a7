#pragma once
// Row decimation of logs: the rule of log.csv (itasc run --log-rate, simulation.log_rate) and of
// view_frames.csv (at most 60 rows per simulated second, io/view_log.hpp).

#include <cmath>

namespace itasc {

/// Keeps the first row of every period 1/rate of simulated time (rate <= 0: every row), so
/// that at most `rate` rows fall in any second [k, k + 1). The rule of log.csv (--log-rate,
/// simulation.log_rate) and of view_frames.csv (at most 60 rows per simulated second).
class RowDecimator {
 public:
  explicit RowDecimator(double rate = 0.0) : rate_(rate) {}
  /// True if the row at time t (non-decreasing from call to call) is kept.
  bool keep(double t) {
    if (!(rate_ > 0)) return true;
    const double bin = std::floor(t * rate_ + 1e-9);
    if (bin <= last_) return false;
    last_ = bin;
    return true;
  }
  double rate() const { return rate_; }

 private:
  double rate_;
  double last_ = -1e300;
};

}  // namespace itasc
