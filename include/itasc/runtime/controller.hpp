#pragma once
// The control (and estimation) cycle as one object a user configures once and steps from
// their own control loop (ARCHITECTURE.md "One control cycle"):
//
//   q -> robot FK -> chi_f warm start (eq. 20 / 26, from the measured change of q)
//     -> [estimator: predict chi_u, P; consistency; correct with z; consistency]
//        or consistency alone when nothing is estimated
//     -> J_q, J_f, J_u -> A = C_q - C_f J_f^-1 J_q, B = C_f J_f^-1 J_u (eq. 21)
//     -> b = ydot_d + K_p (y_d - yhat) + B chiudot (eq. 22-23) -> VelocitySolver -> qdot_d (eq. 24)
//
// Construction allocates every workspace; step() does not allocate and does not throw.

#include <memory>
#include <vector>

#include "itasc/estimation/estimator.hpp"
#include "itasc/runtime/startup_batch.hpp"
#include "itasc/solver/velocity_solver.hpp"
#include "itasc/task/loop_closure.hpp"

namespace itasc {

enum class CycleHealth : std::uint8_t { Ok, Degraded, Failed };
const char* toString(CycleHealth h);

struct CycleStatus {
  CycleHealth health = CycleHealth::Ok;
  SolveReport solver;
  LoopStatus worst_loop = LoopStatus::Converged;
  int worst_loop_feature = -1;        ///< feature index of worst_loop
  bool invalid_input = false;          ///< q not finite or of the wrong size: qdot held at zero
  bool laser_behind = false;           ///< a laser's model spot lies behind it (z <= 0)
  bool watchdog = false;               ///< a measurement stopped arriving: the command is zero
  bool joint_limited = false;          ///< a joint velocity was clipped at a position limit
  EstimatorReport estimator;           ///< meaningful when the task estimates chi_u
};

class Controller {
 public:
  /// Configuration time: copies the task, allocates all workspaces, builds the estimator for
  /// the estimated uncertainty coordinates (if any). Throws ConfigError.
  explicit Controller(const Task& task);

  /// One cycle at time t (s) with measured joint positions q (size n) and measurements z
  /// (one per task measurement; NaN or Inf = no reading, skipped). Writes qdot (size n).
  /// No allocation, no exceptions.
  CycleStatus step(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& z, Eigen::VectorXd& qdot);
  /// The same for a task without measurements.
  CycleStatus step(double t, const Eigen::VectorXd& q, Eigen::VectorXd& qdot) { return step(t, q, no_z_, qdot); }

  const Task& task() const { return task_; }
  /// The model's current chi_u (estimates for estimated coordinates, values for known ones).
  const Eigen::VectorXd& chiu() const { return chiu_; }
  const Vector6& chif(int feature) const { return loops_[static_cast<std::size_t>(feature)].chif; }
  /// The loop's workspace. Of M_q and M_u, a loop closed in closed form holds only the rows of
  /// the coordinates that constraints and measurements read (LoopData::m_rows).
  const LoopData& loop(int feature) const { return loops_[static_cast<std::size_t>(feature)]; }
  const Eigen::VectorXd& y() const { return y_; }
  const Eigen::VectorXd& yd() const { return yd_; }
  const Eigen::MatrixXd& A() const { return A_; }
  const Eigen::VectorXd& b() const { return b_; }
  const RobotData& robotData() const { return robot_data_; }
  const Estimator* estimator() const { return estimator_.get(); }
  Estimator* estimator() { return estimator_.get(); }
  /// Sets chi_u of the model (e.g. to restart from other initial estimates).
  void setChiu(const Eigen::VectorXd& chiu);
  /// Restarts the estimator from another prior (configuration time: may allocate); chi_f
  /// is made consistent again from the features' initial guesses. Returns whether every loop
  /// closed (converged, each laser's spot in front of it): false for an estimate in which the
  /// model has no physical solution at the current q (say, a laser inside the estimated barrel).
  bool resetEstimate(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance);
  /// The linearisation of the measurements used by the last correct(): zhat, H and, when the
  /// second-order terms were due, the Hessians (for tests and diagnostics).
  const LinearizedMeasurements& linearization() const { return meas_; }
  /// The start-up batch, if the task configures one (estimator.startup_batch > 0).
  const StartupBatch* startupBatch() const { return batch_.get(); }
  /// chi_u indices of the estimator's states.
  const std::vector<int>& estimatedIndices() const { return est_; }

 private:
  void consistency(CycleStatus& st);
  void jacobians(CycleStatus& st, LoopParts parts = LoopParts::All);
  void correct(const Eigen::VectorXd& z, CycleStatus& st);
  Task task_;
  RobotData robot_data_;
  std::vector<LoopData> loops_;
  bool all_closed_form_ = true;  // every loop solved in closed form: no warm starts
  std::vector<char> angles_measured_;  // per loop: a measurement reads an angle of its chi_f
  std::vector<LoopStatus> loop_status_;  // of the last consistency step, per feature
  // The concrete (final) filter: the cycle calls it without virtual dispatch; users see the
  // Estimator interface through estimator().
  std::unique_ptr<ExtendedKalmanFilter> estimator_;
  std::unique_ptr<VelocitySolver> solver_;
  std::unique_ptr<StartupBatch> batch_;  // the start-up batch, if configured
  Eigen::VectorXd chiu_, chiu_dot_, dq_, y_, yd_, b_, no_z_;
  Eigen::MatrixXd A_;
  std::vector<int> est_;  // chi_u index of each estimator state
  Eigen::VectorXd x_vel_;
  LinearizedMeasurements meas_;
  std::vector<LoopData> scratch_;  // loops at perturbed chi_u, for the Hessians
  std::vector<std::vector<char>> depends_;  // depends_[k][f]: loop f involves estimator state k
  Eigen::MatrixXd H_plus_;
  int cycles_since_hessian_ = 1 << 30;
  Eigen::VectorXd last_reading_;  // time of the last usable reading, per measurement
  /// Predictions and H at the current loops (rows of M_u), into `zhat`, `H`.
  void linearize(const std::vector<LoopData>& loops, Eigen::VectorXd* zhat, Eigen::MatrixXd& H) const;
  void hessians();
  Vector6 dchif_, dchif_q_;  // a warm start's step; its M_q dq part
  Eigen::VectorXd chiu_consistent_, dchiu_;  // chi_u of the last consistency step; its change since
  bool jacobians_fresh_ = false;             // Jacobians ran since that consistency step (M_u at it)
  Eigen::VectorXd q_now_, q_consistent_;     // q of this cycle; q of the last consistency step
  std::vector<char> mu_valid_;               // per loop: its last Jacobians did not fail (M_u current)
  std::vector<char> mq_valid_;               // per loop: the same for M_q (computed by LoopParts::All only)
  std::vector<Vector6> chif_unwarmed_;       // per loop: chi_f before the warm start
  std::vector<Vector6> q_remainder_;         // per loop: chi_f - (chi_f before + M_q dq) of the last q-only warm start
  std::vector<char> q_remainder_valid_;
  Eigen::VectorXd dq_last_;                  // dq of that warm start
  double t_prev_ = 0.0, t_now_ = 0.0;
  bool first_ = true;
};

}  // namespace itasc
