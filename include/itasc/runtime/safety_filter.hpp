#pragma once
// The safety filter at the end of the cycle (ROBUSTNESS.md; RuntimeOptions):
//  * joint-position limits as bounds on qdot, for the velocity solver (which keeps them as hard
//    constraints above every priority level, velocity_solver.hpp): a bounded joint at
//    distance d = upper - margin - q from its stopping point may move towards it at most at
//        min(d / dt, sqrt(2 a d))      (a: its acceleration limit; dt: the last cycle time),
//    so that it reaches the point within the cycle at most, and can brake at a to arrive there
//    at zero speed; 0 at or beyond the point (a joint is never pushed: the box always holds 0).
//    The same towards lower + margin. The velocity limits are the solver's own bounds;
//  * watchdog: a measurement without a usable reading for longer than watchdog_timeout zeroes
//    the command until readings return;
//  * health: Failed where the solver failed or the watchdog holds; Degraded where the solver
//    damped, scaled or missed a level, a loop is not cleanly converged, a spot lies behind its
//    sensor, or a joint was held at a bound.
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
  /// The position-limit bounds on qdot at q, dt after the last cycle (0 on the first: the
  /// braking term alone); +-inf for an unbounded joint or with limit_joint_positions off.
  void bounds(double dt, const Eigen::VectorXd& q, Eigen::VectorXd& lower, Eigen::VectorXd& upper) const;
  /// Watchdog and health on the solver's qdot at time t.
  void apply(double t, Eigen::VectorXd& qdot, CycleStatus& st) const;

 private:
  const Task& task_;
  bool watch_ = false;
  Eigen::VectorXd last_reading_;  // time of the last usable reading, per measurement
};

}  // namespace itasc
