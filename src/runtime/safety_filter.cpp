#include "itasc/runtime/safety_filter.hpp"

#include <algorithm>

namespace itasc {

SafetyFilter::SafetyFilter(const Task& task, bool watch_readings)
    : task_(task), watch_(watch_readings && task.runtime.watchdog_timeout > 0) {
  last_reading_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(task_.measurements.size()));
}

void SafetyFilter::noteReadings(double t, const Eigen::VectorXi& valid) {
  for (Eigen::Index j = 0; j < valid.size(); ++j)
    if (valid[j]) last_reading_[j] = t;
}

void SafetyFilter::apply(double t, double dt, const Eigen::VectorXd& q, Eigen::VectorXd& qdot, CycleStatus& st) const {
  if (task_.runtime.limit_joint_positions && dt > 0 && st.solver.status != SolverStatus::Failed) {
    for (int i = 0; i < task_.numJoints(); ++i) {
      const JointLimits& l = task_.robot.joints()[static_cast<std::size_t>(i)].limits;
      if (!l.bounded) continue;
      const double hi = std::max(0.0, (l.upper - q[i]) / dt), lo = std::min(0.0, (l.lower - q[i]) / dt);
      if (qdot[i] > hi || qdot[i] < lo) {
        qdot[i] = std::clamp(qdot[i], lo, hi);
        st.joint_limited = true;
      }
    }
  }
  if (watch_)
    for (Eigen::Index j = 0; j < last_reading_.size(); ++j)
      if (t - last_reading_[j] > task_.runtime.watchdog_timeout) st.watchdog = true;
  if (st.watchdog) qdot.setZero();
  if (st.solver.status == SolverStatus::Failed || st.watchdog)
    st.health = CycleHealth::Failed;
  else if (st.solver.status == SolverStatus::Degraded || st.worst_loop != LoopStatus::Converged || st.behind_sensor ||
           st.joint_limited)
    st.health = CycleHealth::Degraded;
}

}  // namespace itasc
