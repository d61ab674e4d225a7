#include "itasc/runtime/safety_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace itasc {

SafetyFilter::SafetyFilter(const Task& task, bool watch_readings)
    : task_(task), watch_(watch_readings && task.runtime.watchdog_timeout > 0) {
  last_reading_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(task_.measurements.size()));
  timed_out_.assign(task_.measurements.size(), 0);
  const int n = task_.numJoints();
  qdot_last_.setZero(n);
  delta_.setZero(n);
  vmax_.resize(n);
  for (int i = 0; i < n; ++i)
    vmax_[i] = task_.robot.joints()[static_cast<std::size_t>(i)].limits.velocity * task_.solver.velocity_limit_factor;
}

const std::uint8_t* SafetyFilter::watch(double t, CycleStatus& st) {
  if (!watch_) return nullptr;
  for (Eigen::Index j = 0; j < last_reading_.size(); ++j) {
    const bool out = t - last_reading_[j] > task_.runtime.watchdog_timeout;
    timed_out_[static_cast<std::size_t>(j)] = out;
    st.watchdog = st.watchdog || out;
  }
  return timed_out_.data();
}

void SafetyFilter::shape(double t, double dt, bool transition, bool hold, const Eigen::VectorXd& lower,
                         const Eigen::VectorXd& upper, Eigen::VectorXd& qdot, CycleStatus& st) {
  if (transition) {
    delta_ = qdot_last_ - qdot;
    double T = hold ? 0.0 : task_.runtime.transition_time;
    for (Eigen::Index i = 0; i < delta_.size(); ++i) T = std::max(T, std::abs(delta_[i]) / acceleration(static_cast<int>(i)));
    ramp_time_ = std::max(T, dt);
    ramp_from_ = t - dt;  // the last cycle: the first step is already dt / T of delta
    ramping_ = delta_.cwiseAbs().maxCoeff() > 0;
  }
  if (ramping_) {
    const double w = 1.0 - (t - ramp_from_) / ramp_time_;
    if (w > 0) {
      qdot.noalias() += w * delta_;
      qdot = qdot.cwiseMin(upper).cwiseMin(vmax_).cwiseMax(lower).cwiseMax(-vmax_);
      st.ramping = true;
    } else {
      ramping_ = false;
    }
  }
  qdot_last_ = qdot;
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

void SafetyFilter::apply(CycleStatus& st) const {
  st.joint_limited = st.solver.saturated > 0;
  if (st.solver.status == SolverStatus::Failed || st.held)
    st.health = CycleHealth::Failed;
  else if (st.solver.status == SolverStatus::Degraded || st.worst_loop != LoopStatus::Converged || st.behind_sensor ||
           st.joint_limited || st.features_lost > 0 || st.ramping || st.watchdog)
    st.health = CycleHealth::Degraded;
}

}  // namespace itasc
