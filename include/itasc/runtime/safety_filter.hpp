#pragma once
// The safety filter at the end of the cycle (ROBUSTNESS.md; RuntimeOptions):
//  * joint-position limits as bounds on qdot, for the velocity solver (which keeps them as hard
//    constraints above every priority level, velocity_solver.hpp): a bounded joint at
//    distance d = upper - margin - q from its stopping point may move towards it at most at
//        min(d / dt, sqrt(2 a d))      (a: its acceleration limit; dt: the last cycle time),
//    so that it reaches the point within the cycle at most, and can brake at a to arrive there
//    at zero speed; 0 at or beyond the point (a joint is never pushed: the box always holds 0).
//    The same towards lower + margin. The velocity limits are the solver's own bounds;
//  * watchdog: which measurements have had no usable reading for longer than watchdog_timeout
//    (their on_timeout action is FeatureHealth's);
//  * the velocity ramp and the controlled stop (shape): at a transition (a feature leaves or
//    re-enters the cycle, the robot starts or stops holding) at cycle t_k, with qdot_{k-1} the
//    last command and qdot* the new one (the solve's; 0 while holding), the command is
//        qdot(t) = qdot*(t) + max(0, 1 - (t - t_{k-1}) / T) (qdot_{k-1} - qdot*(t_k)),
//    continuous at the switch (Mansard et al.'s smooth task transition, with a linear blend),
//    T = max(transition_time, max_i |delta_i| / a_i) for a change of rows. The blend leaves
//    the rows that are served both before and after the switch (A_s, the rows of the other
//    features) to their own solve but for the mismatch they had at the switch, which decays
//    as fast as the acceleration limits allow: with c0 = A_s(t_k) delta and its own weight
//    w_c(t) = max(0, 1 - (t - t_{k-1}) / T_c), at every cycle of the ramp the offset is
//    corrected at the current A_s, with the solver's joint weights W,
//        delta_s = delta - W^-1 A_s^T G^-1 (A_s delta - (w_c / w) c0),
//        G = A_s W^-1 A_s^T + eps I,  eps = 1e-10,
//    so that A_s qdot = A_s qdot* + w_c c0 through the ramp (w: the blend's weight). T_c is the
//    time the joint velocity carrying c0, W^-1 A_s^T G^-1 c0, needs at the joints' acceleration
//    limits (one cycle at least, T at most): the command changes at the switch by at most
//    a_i dt per joint beyond the plain blend, and a feature that drops or returns disturbs the
//    others' tracking by the decaying w_c c0 only (where A_s changes over the ramp, the frozen
//    delta alone would give A_s(t) delta, which grows; removing c0 at once is a step in qdot
//    where c0 is large). For the start of a hold T = max_i |delta_i| / a_i, so that the stop decelerates at the
//    acceleration limit of the joint that needs longest and along the direction it moved in.
//    While it blends, the command is kept in the joint bounds (position braking, velocity
//    limits), which hold 0;
//  * health: Failed where the solver failed or the robot holds; Degraded where the solver
//    damped, scaled or missed a level, a loop is not cleanly converged, a spot lies behind its
//    sensor, a feature is not served, the command blends, or a joint was held at a bound.
// Configuration allocates; the cycle's methods do not.

#include <cstdint>
#include <vector>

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
  /// The watchdog at time t: per measurement, 1 where it timed out (st.watchdog if any);
  /// nullptr without a watchdog.
  const std::uint8_t* watch(double t, CycleStatus& st);
  /// The ramp and the controlled stop (see above) on qdot (the solve's, or zero while holding)
  /// at time t, dt after the last cycle; `transition`: the rows that count changed, or the
  /// hold started or ended at this cycle. [lower, upper]: the position-limit bounds.
  /// A: the task's rows at this cycle; served: per row, 1 where the row is its own constraint
  /// and served (FeatureHealth::servedRows).
  void shape(double t, double dt, bool transition, bool hold, const Eigen::VectorXd& lower,
             const Eigen::VectorXd& upper, const Eigen::MatrixXd& A, const std::vector<std::uint8_t>& served,
             Eigen::VectorXd& qdot, CycleStatus& st);
  /// A cycle without a command (invalid input): the next one starts from rest.
  void stopped() {
    qdot_last_.setZero();
    ramping_ = false;
    c0_.setZero();
  }
  /// The cycle's health from its status (solver, loops, holds, ramp, joint bounds).
  void apply(CycleStatus& st) const;
  /// The blend's weight w at the last cycle (0 when it did not blend).
  double rampWeight() const { return ramp_weight_; }
  /// The weight w_c of the steady rows' mismatch at the last cycle (0 when it did not blend).
  double mismatchWeight() const { return mismatch_weight_; }
  /// Per row, the steady rows' mismatch at the last switch, c0 = A_s(t_k) delta (m/s or
  /// rad/s, as the rows; 0 for rows not served across it): A_s qdot = A_s qdot* + w_c c0.
  const Eigen::VectorXd& rampMismatch() const { return c0_; }

 private:
  double acceleration(int i) const {
    return task_.acceleration_limits.size() ? task_.acceleration_limits[i] : Task::kDefaultAcceleration;
  }

  const Task& task_;
  bool watch_ = false;
  Eigen::VectorXd last_reading_;  // time of the last usable reading, per measurement
  std::vector<std::uint8_t> timed_out_;
  /// As_ and the Cholesky factor of G_ from the steady rows of A; false: none steady (or failed).
  bool factorSteady(const Eigen::MatrixXd& A);
  /// At the switch: c0_ and its decay time mismatch_time_ (after factorSteady).
  void mismatchAtSwitch(double dt);
  /// delta_ corrected so that A_s delta_s = rho c0_, into blend_ (after factorSteady).
  void correctOffset(double rho);

  Eigen::VectorXd qdot_last_, delta_, vmax_;  // the last command; the blend's offset; velocity limits
  std::vector<std::uint8_t> served_last_, steady_;  // per row: served at the last cycle; across the switch
  Eigen::MatrixXd As_, G_;                    // steady rows W^-1/2-scaled (zero rows elsewhere); their Gram
  Eigen::VectorXd inv_sqrt_w_, blend_, r_, c0_;
  double ramp_from_ = 0.0, ramp_time_ = 0.0, ramp_weight_ = 0.0, mismatch_time_ = 0.0, mismatch_weight_ = 0.0;
  bool ramping_ = false, project_ = false;  // project_: the switch's correction succeeded
};

}  // namespace itasc
