#include "itasc/runtime/safety_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "itasc/solver/cholesky.hpp"

namespace itasc {

namespace {
/// r <- G^-1 r with G = L L^T, L in the lower triangle of `L` (choleskyInPlace).
void solveFactored(const Eigen::MatrixXd& L, Eigen::VectorXd& r) {
  L.triangularView<Eigen::Lower>().solveInPlace(r);
  L.triangularView<Eigen::Lower>().transpose().solveInPlace(r);
}
}  // namespace

SafetyFilter::SafetyFilter(const Task& task, bool watch_readings)
    : task_(task), watch_(watch_readings && task.runtime.watchdog_timeout > 0) {
  last_reading_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(task_.measurements.size()));
  timed_out_.assign(task_.measurements.size(), 0);
  const int n = task_.numJoints();
  qdot_last_.setZero(n);
  delta_.setZero(n);
  const std::size_t m = static_cast<std::size_t>(task_.numConstraints());
  served_last_.assign(m, 0);  // the first cycle is a switch from rest: nothing steady
  steady_.assign(m, 0);
  As_.setZero(static_cast<Eigen::Index>(m), n);
  G_.setZero(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(m));
  inv_sqrt_w_.setOnes(n);
  if (task_.joint_weights.size() == n) inv_sqrt_w_ = task_.joint_weights.cwiseSqrt().cwiseInverse();
  blend_.setZero(n);
  r_.setZero(static_cast<Eigen::Index>(m));
  c0_.setZero(static_cast<Eigen::Index>(m));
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

bool SafetyFilter::factorSteady(const Eigen::MatrixXd& A) {
  // In the coordinates qdot = W^-1/2 v the weighted correction is the plain one, with
  // A~ = A_s W^-1/2 (zero rows where not steady) and its Gram G = A~ A~^T + eps I.
  bool any = false;
  for (Eigen::Index i = 0; i < As_.rows(); ++i) {
    const bool on = steady_[static_cast<std::size_t>(i)];
    any = any || on;
    if (on)
      As_.row(i) = A.row(i).cwiseProduct(inv_sqrt_w_.transpose());
    else
      As_.row(i).setZero();
  }
  if (!any) return false;
  G_.noalias() = As_ * As_.transpose();
  G_.diagonal().array() += 1e-10;
  for (Eigen::Index i = 0; i < G_.rows(); ++i)
    if (!steady_[static_cast<std::size_t>(i)]) G_(i, i) = 1.0;  // a decoupled unit row
  return choleskyInPlace(G_);
}

void SafetyFilter::mismatchAtSwitch(double dt) {
  // c0 = A_s delta, and the joint velocity that carries it, W^-1 A_s^T G^-1 c0: its decay time
  // is the longest any joint needs at its acceleration limit (one cycle at least, the ramp's at
  // most), so that removing it accelerates no joint beyond its limit.
  blend_ = delta_.cwiseQuotient(inv_sqrt_w_);  // W^1/2 delta
  c0_.noalias() = As_ * blend_;
  r_ = c0_;
  solveFactored(G_, r_);
  blend_.noalias() = As_.transpose() * r_;
  double T = dt;
  for (Eigen::Index i = 0; i < blend_.size(); ++i)
    T = std::max(T, std::abs(blend_[i] * inv_sqrt_w_[i]) / acceleration(static_cast<int>(i)));
  mismatch_time_ = std::min(T, ramp_time_);
}

void SafetyFilter::correctOffset(double rho) {
  // delta_s = delta - W^-1/2 A~^T G^-1 (A~ W^1/2 delta - rho c0): A_s delta_s = rho c0.
  blend_ = delta_.cwiseQuotient(inv_sqrt_w_);
  r_.noalias() = As_ * blend_;
  r_.noalias() -= rho * c0_;
  solveFactored(G_, r_);
  blend_.noalias() -= As_.transpose() * r_;
  blend_ = blend_.cwiseProduct(inv_sqrt_w_);
}

void SafetyFilter::shape(double t, double dt, bool transition, bool hold, const Eigen::VectorXd& lower,
                         const Eigen::VectorXd& upper, const Eigen::MatrixXd& A,
                         const std::vector<std::uint8_t>& served, Eigen::VectorXd& qdot, CycleStatus& st) {
  // While the robot holds no row is served (its command is the stop).
  if (transition)
    for (std::size_t i = 0; i < steady_.size(); ++i) steady_[i] = !hold && served_last_[i] && served[i];
  for (std::size_t i = 0; i < served_last_.size(); ++i) served_last_[i] = !hold && served[i];
  if (transition) {
    delta_ = qdot_last_ - qdot;
    double T = hold ? 0.0 : task_.runtime.transition_time;
    for (Eigen::Index i = 0; i < delta_.size(); ++i) T = std::max(T, std::abs(delta_[i]) / acceleration(static_cast<int>(i)));
    ramp_time_ = std::max(T, dt);
    ramp_from_ = t - dt;  // the last cycle: the first step is already dt / T of delta
    ramping_ = delta_.cwiseAbs().maxCoeff() > 0;
    c0_.setZero();
  }
  ramp_weight_ = mismatch_weight_ = 0.0;
  if (ramping_) {
    const double w = 1.0 - (t - ramp_from_) / ramp_time_;
    if (w > 0) {
      // The switch sets c0 (project_: its factorisation succeeded); a later cycle whose
      // factorisation fails (a non-finite A) falls back to the plain offset.
      const bool projected = (transition || project_) && factorSteady(A);
      if (transition) {
        project_ = projected;
        if (projected) mismatchAtSwitch(dt);
      }
      if (projected) {
        mismatch_weight_ = std::max(0.0, 1.0 - (t - ramp_from_) / mismatch_time_);
        correctOffset(mismatch_weight_ / w);
        qdot.noalias() += w * blend_;
      } else {
        qdot.noalias() += w * delta_;
      }
      ramp_weight_ = w;
      qdot = qdot.cwiseMin(upper).cwiseMin(vmax_).cwiseMax(lower).cwiseMax(-vmax_);
      st.ramping = true;
    } else {
      ramping_ = false;
      c0_.setZero();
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
           st.joint_limited || st.features_lost > 0 || st.ramping || st.watchdog || st.bad_references > 0)
    st.health = CycleHealth::Degraded;
}

}  // namespace itasc
