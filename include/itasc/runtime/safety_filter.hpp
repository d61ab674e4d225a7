#pragma once
// The safety filter at the end of the cycle (ROBUSTNESS.md; RuntimeOptions):
//  * joint-position limiter: a joint's velocity is clipped so that q + qdot dt stays within its
//    limits over the next cycle (dt: the last cycle time);
//  * watchdog: a measurement without a usable reading for longer than watchdog_timeout zeroes
//    the command until readings return;
//  * health: Failed where the solver failed or the watchdog holds; Degraded where the solver
//    damped, scaled or missed a level, a loop is not cleanly converged, a spot lies behind its
//    sensor, or a joint was limited.
// Configuration allocates; the cycle's methods do not.

#include "itasc/runtime/cycle_status.hpp"
#include "itasc/task/task.hpp"

namespace itasc {

class SafetyFilter {
 public:
  /// Configuration time: `watch_readings` enables the watchdog over the task's measurements
  /// (a task that estimates something). `task` must outlive the filter.
  SafetyFilter(const Task& task, bool watch_readings);

  /// The watchdog counts from time t (the first cycle).
  void start(double t) { last_reading_.setConstant(t); }
  /// Readings usable at time t (valid[j] != 0).
  void noteReadings(double t, const Eigen::VectorXi& valid);
  /// Limiter, watchdog and health on the solver's qdot at (t, q), dt after the last cycle.
  void apply(double t, double dt, const Eigen::VectorXd& q, Eigen::VectorXd& qdot, CycleStatus& st) const;

 private:
  const Task& task_;
  bool watch_ = false;
  Eigen::VectorXd last_reading_;  // time of the last usable reading, per measurement
};

}  // namespace itasc
