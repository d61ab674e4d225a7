#include "itasc/runtime/safety_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace itasc {

SafetyFilter::SafetyFilter(const Task& task, bool watch_readings)
    : task_(task), watch_(watch_readings && task.runtime.watchdog_timeout > 0) {
  last_reading_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(task_.measurements.size()));
}

void SafetyFilter::noteReadings(double t, const Eigen::VectorXi& valid) {
  for (Eigen::Index j = 0; j < valid.size(); ++j)
    if (valid[j]) last_reading_[j] = t;
}

void SafetyFilter::bounds(double dt, const Eigen::VectorXd& q, Eigen::VectorXd& lower, Eigen::VectorXd& upper) const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double margin = task_.runtime.joint_limit_margin;
  for (int i = 0; i < task_.numJoints(); ++i) {
    const JointLimits& l = task_.robot.joints()[static_cast<std::size_t>(i)].limits;
    if (!task_.runtime.limit_joint_positions || !l.bounded) {
      lower[i] = -kInf;
      upper[i] = kInf;
      continue;
    }
    const double a = task_.acceleration_limits.size() ? task_.acceleration_limits[i] : Task::kDefaultAcceleration;
    const double v = l.velocity * task_.solver.velocity_limit_factor;  // the solver's own bound
    // The largest speed towards a stopping point d >= 0 away (d = 0: stand still); +inf where
    // the velocity limit binds first (2 a d >= v^2 and d / dt >= v: no square root).
    auto towards = [&](double d) {
      if (!(d > 0)) return 0.0;
      if (2.0 * a * d >= v * v && (dt <= 0 || d >= v * dt)) return kInf;
      const double brake = std::sqrt(2.0 * a * d);
      return dt > 0 ? std::min(d / dt, brake) : brake;
    };
    upper[i] = towards(l.upper - margin - q[i]);
    lower[i] = -towards(q[i] - (l.lower + margin));
  }
}

void SafetyFilter::apply(double t, Eigen::VectorXd& qdot, CycleStatus& st) const {
  st.joint_limited = st.solver.saturated > 0;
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
