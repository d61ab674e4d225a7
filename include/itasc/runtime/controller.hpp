#pragma once
// The control (and estimation) cycle as one object a user configures once and steps from
// their own control loop (ARCHITECTURE.md "One control cycle"; docs/design.md "The cycle"):
//
//   q -> robot FK -> predict: chi_u by its known velocity, the estimator's time update
//     -> close: LoopSet::consistency (chi_f warm start from the measured change of q, eq. 20/26)
//     -> [correct: EstimationStage (the estimator evaluates the MeasurementModel through the
//         loops) -> close again]
//     -> rows: TaskRows (A = C_f M_q, b = ydot_d + K_p (y_d - yhat) + B chiudot, eq. 21-23)
//     -> health: FeatureHealth (a feature whose loop has no physical solution leaves the cycle,
//        steered back by its recovery output; the robot holds only as the policies say)
//     -> solve: VelocitySolver (eq. 24) over the rows that count, under the SafetyFilter's joint
//        bounds (position limits with braking, velocity limits: hard, above every level)
//     -> SafetyFilter (ramp at a transition, controlled stop, health) -> qdot_d
//
// The task is shared by the stages, never copied after construction. Construction allocates
// every workspace; step() does not allocate and does not throw.

#include <memory>
#include <vector>

#include "itasc/runtime/cycle_status.hpp"
#include "itasc/runtime/estimation_stage.hpp"
#include "itasc/runtime/feature_health.hpp"
#include "itasc/runtime/loop_set.hpp"
#include "itasc/runtime/safety_filter.hpp"
#include "itasc/runtime/startup_batch.hpp"
#include "itasc/runtime/task_rows.hpp"
#include "itasc/solver/velocity_solver.hpp"

namespace itasc {

class Controller {
 public:
  /// Configuration time: shares the task (validated), allocates all workspaces, builds the
  /// estimator for the estimated uncertainty coordinates (if any) and closes every loop at q0.
  /// Throws ConfigError.
  explicit Controller(std::shared_ptr<const Task> task);
  /// The same from a task copied once into a shared one.
  explicit Controller(const Task& task) : Controller(std::make_shared<const Task>(task)) {}
  // The stages refer to each other: a Controller stays where it was built.
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  /// One cycle at time t (s) with measured joint positions q (size n) and measurements z
  /// (one per task measurement; NaN or Inf = no reading, skipped). Writes qdot (size n).
  /// No allocation, no exceptions. q, z and qdot may be any contiguous Eigen vector with
  /// storage (a VectorXd, an Eigen::Map of a driver's buffer, a segment of a vector): they are
  /// read and written in place. A strided or computed q or z (a row of a matrix, `q + dq`) would
  /// be evaluated into a temporary, which allocates: pass such inputs through a vector of your
  /// own. The Controller keeps no reference to them after the call.
  CycleStatus step(double t, Eigen::Ref<const Eigen::VectorXd> q, Eigen::Ref<const Eigen::VectorXd> z,
                   Eigen::Ref<Eigen::VectorXd> qdot);
  /// The same for a task without measurements.
  CycleStatus step(double t, Eigen::Ref<const Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qdot) {
    return step(t, q, no_z_, qdot);
  }

  /// References that change online (TaskRows::holdTarget, setGain; VelocitySolver::setWeight),
  /// by constraint name: hold the constraint's target at `value` (its unit; ydot_d = 0) until
  /// released; set its K_p; set its weight W_y within its level (> 0).
  /// The shared task stays as it was. Between cycles; false for an unknown name or a bad value.
  bool holdTarget(const std::string& constraint, double value) { return rows_.holdTarget(constraintIndex(constraint), value); }
  bool releaseTarget(const std::string& constraint) { return rows_.releaseTarget(constraintIndex(constraint)); }
  bool setGain(const std::string& constraint, double gain) { return rows_.setGain(constraintIndex(constraint), gain); }
  bool setWeight(const std::string& constraint, double weight) { return solver_.setWeight(constraintIndex(constraint), weight); }
  /// The same by constraint index (constraintIndex), for the control loop: no string.
  bool holdTarget(int constraint, double value) { return rows_.holdTarget(constraint, value); }
  bool releaseTarget(int constraint) { return rows_.releaseTarget(constraint); }
  bool setGain(int constraint, double gain) { return rows_.setGain(constraint, gain); }
  bool setWeight(int constraint, double weight) { return solver_.setWeight(constraint, weight); }
  /// A trajectory given as a callback (TrajectoryCallback: y_d, ydot_d at t, non-owning) for
  /// constraint `constraint`, instead of the task file's, until cleared with an empty one. A
  /// held target takes precedence. Between cycles; false for an unknown name or an inequality
  /// constraint. The callback runs inside step(): it must not allocate, block or throw for step()
  /// to keep its guarantees.
  bool setTrajectory(const std::string& constraint, TrajectoryCallback trajectory) {
    return rows_.setTrajectory(constraintIndex(constraint), trajectory);
  }
  bool setTrajectory(int constraint, TrajectoryCallback trajectory) { return rows_.setTrajectory(constraint, trajectory); }
  /// Index of a constraint by name, -1 if none.
  int constraintIndex(const std::string& name) const;

  const Task& task() const { return *task_; }
  const std::shared_ptr<const Task>& sharedTask() const { return task_; }
  /// The model's current chi_u (estimates for estimated coordinates, values for known ones).
  const Eigen::VectorXd& chiu() const { return chiu_; }
  const Vector6& chif(int feature) const { return loops_.loop(feature).chif; }
  /// The loop's workspace. Of M_q and M_u, a loop closed in closed form holds only the rows of
  /// the coordinates that constraints and measurements read (LoopData::m_rows).
  const LoopData& loop(int feature) const { return loops_.loop(feature); }
  const Eigen::VectorXd& y() const { return rows_.y(); }
  const Eigen::VectorXd& yd() const { return rows_.yd(); }
  const Eigen::MatrixXd& A() const { return rows_.A(); }
  const Eigen::VectorXd& b() const { return rows_.b(); }
  const RobotData& robotData() const { return robot_data_; }
  /// Per-feature health at the last cycle (FeatureHealth): state, why it is not served, the
  /// recovery output of a re-acquiring feature.
  const FeatureHealth& health() const { return health_; }
  /// The safety filter (the ramp's weight and mismatch, for diagnostics and tests).
  const SafetyFilter& safety() const { return safety_; }
  const Estimator* estimator() const { return estimation_.estimator(); }
  Estimator* estimator() { return estimation_.estimator(); }
  /// Restarts the estimator from another prior (configuration time: may allocate); chi_f
  /// is made consistent again from the features' initial guesses. Returns whether every loop
  /// closed physically (converged, each spot in front of its sensor): false for an estimate in
  /// which the model has no solution at the current q (say, a laser inside the estimated barrel):
  /// then the estimate, chi_u and chi_f are as they were (a start-up batch starts again from
  /// that estimate). Throws std::invalid_argument for a covariance that is not positive definite.
  bool resetEstimate(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance);
  /// Moves the estimate of uncertainty coordinate u (an estimated one) by delta, its covariance
  /// kept: a wrong estimate forced between cycles (fault injection, SensorFault::EstimateOffset).
  /// No allocation; false if u is not estimated.
  bool offsetEstimate(int u, double delta) {
    if (!estimation_.offset(u, delta, chiu_)) return false;
    loops_.jumped();  // a jump of chi_u: no warm start from the old one
    return true;
  }
  /// The linearisation of the measurements used by the last update: zhat, H and, when the
  /// second-order terms were due, the Hessians (for tests and diagnostics).
  const LinearizedMeasurements& linearization() const { return estimation_.linearization(); }
  /// The start-up batch, if the task configures one (estimator.startup_batch > 0).
  const StartupBatch* startupBatch() const { return estimation_.startupBatch(); }
  /// chi_u indices of the estimator's states.
  const std::vector<int>& estimatedIndices() const { return estimation_.estimatedIndices(); }
  const MeasurementModel& measurementModel() const { return estimation_.model(); }

 private:
  std::shared_ptr<const Task> task_;
  RobotData robot_data_;
  TaskRows rows_;
  LoopSet loops_;
  EstimationStage estimation_;
  VelocitySolver solver_;
  SafetyFilter safety_;
  FeatureHealth health_;
  bool held_ = false;
  // q_now_, z_now_, qdot_now_: step()'s own copies of its arguments (the stages take VectorXd).
  Eigen::VectorXd chiu_, chiu_dot_, q_now_, z_now_, qdot_now_, no_z_, qdot_lower_, qdot_upper_;
  double t_prev_ = 0.0;
  bool first_ = true;
};

}  // namespace itasc
