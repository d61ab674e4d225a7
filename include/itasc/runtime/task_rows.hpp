#pragma once
// The task's rows of the velocity problem (paper eq. 15, 17, 21-23): for each constraint i
// on output y_i = C_q q + C_f chi_f,
//
//   A_i = C_f M_q (a feature coordinate: row c of M_q = J_vkc^-1 J_q)   or  e_j^T (joint j),
//   b_i = ydot_d,i + K_p,i (y_d,i - y_i) + (B chiudot)_i,   B chiudot = -C_f M_u chiudot,
//
// with y_d, ydot_d from the constraint's trajectory at t and chiudot the known velocities of
// the uncertainty coordinates (eq. 27). Configuration allocates; assemble() does not.

#include <vector>

#include "itasc/task/loop_closure.hpp"

namespace itasc {

/// Derived output o (Output::Kind::Derived) at chi_f: its value h(chi_f), and its gradient
/// dh/dchi_f into `gradient` (FeatureKind::derivedOutput). No allocation.
double derivedOutputValue(const Task& task, const Output& o, const Vector6& chif, Vector6& gradient);

class TaskRows {
 public:
  /// Configuration time. `task` must outlive the rows.
  explicit TaskRows(const Task& task);

  /// y, y_d, A and b at time t, from loops closed at (q, chi_u) with M_q and M_u current.
  void assemble(double t, const Eigen::VectorXd& q, const std::vector<LoopData>& loops, const Eigen::VectorXd& chiu_dot);
  /// y and y_d only (a cycle that does not solve: chi_f of a failed loop is its last good value).
  void outputs(double t, const Eigen::VectorXd& q, const std::vector<LoopData>& loops);

  /// References that change while the task runs, on the rows' own data (the shared task stays
  /// read-only, so parallel controllers never see each other's changes). Row i is constraint i.
  /// A held target replaces the trajectory by the constant `value` (ydot_d = 0) until released;
  /// the gain K_p (1/s, >= 0) starts at the constraint's. No allocation; false (and nothing
  /// changed) for a row out of range or a non-finite or negative value.
  bool holdTarget(int row, double value);
  bool releaseTarget(int row);
  bool setGain(int row, double gain);
  /// Row i follows `trajectory` (a caller's callback, TrajectoryCallback) instead of the task
  /// file's; an empty one goes back to the file's. A held target still takes precedence. False
  /// (nothing changed) for a row out of range or an inequality row (it has no trajectory).
  bool setTrajectory(int row, TrajectoryCallback trajectory);
  /// Rows whose callback gave no finite reference at the last time evaluated (each keeps its
  /// last good target, ydot_d = 0).
  int badReferences() const;
  double gain(int row) const { return gain_[static_cast<std::size_t>(row)]; }
  /// y_d, ydot_d of row i at t: its trajectory, or its held target.
  void desired(int i, double t, double& yd, double& yd_dot) const { target(i, t, yd, yd_dot); }

  /// Per-feature health (FeatureHealth): row i counts in the solve or not; row i replaced, after
  /// assemble, by A_i = a^T, b_i = b (a recovery output). No allocation.
  void setActive(int row, bool on) { active_[static_cast<std::size_t>(row)] = on ? 1 : 0; }
  /// A row that re-enters at time t with its output `offset` = y_d - y from its path rejoins
  /// the path over `duration` (s): y_d - (1 - S) offset, ydot_d + S' offset, S a quintic
  /// smoothstep from 0 to 1, instead of a step of the error K_p offset (FeatureHealth).
  void rejoin(int row, double t, double offset, double duration);
  void setRow(int row, const Eigen::VectorXd& a, double b) {
    A_.row(row) = a.transpose();
    b_[row] = b;
  }

  /// Per feature: the coordinates of its chi_f that some constraint reads (bit i: coordinate i).
  const std::vector<std::uint8_t>& constrainedCoordinates() const { return constrained_; }
  /// The mask of the rows that count (1) in the solve (VelocitySolver::solve): every row while
  /// every feature is served; a feature's rows are masked out when it is dropped.
  const std::vector<std::uint8_t>& active() const { return active_; }
  const Eigen::MatrixXd& A() const { return A_; }
  const Eigen::VectorXd& b() const { return b_; }
  const Eigen::VectorXd& y() const { return y_; }
  const Eigen::VectorXd& yd() const { return yd_; }
  /// Row bounds of the inequality rows (Constraint::inequality): the velocity damper
  /// K (lower - y) + (B chiudot)_i <= A_i qdot <= K (upper - y) + (B chiudot)_i; -+inf for an
  /// equality row and for a side without a bound. For an inequality row, yd() is y clamped
  /// to [lower, upper] (yd - y: the violation) and b() is unused.
  const Eigen::VectorXd& rowLower() const { return row_lo_; }
  const Eigen::VectorXd& rowUpper() const { return row_hi_; }

 private:
  const Task& task_;
  /// y_d, ydot_d of row i at t: its trajectory, or its held target.
  void target(int i, double t, double& yd, double& yd_dot) const;

  std::vector<std::uint8_t> constrained_, active_;
  std::vector<double> gain_, held_value_;
  std::vector<double> rejoin_offset_, rejoin_from_, rejoin_time_;  // per row; offset 0: none
  std::vector<std::uint8_t> held_;
  // Callbacks (TrajectoryCallback), per row: evaluated once per distinct t, their last result
  // kept (target() is const and called several times per cycle: outputs, assemble, health).
  std::vector<TrajectoryCallback> callback_;
  mutable std::vector<double> cb_t_, cb_yd_, cb_yd_dot_;
  mutable std::vector<std::uint8_t> cb_good_, cb_failed_;  // a good value seen; the last call failed
  Eigen::MatrixXd A_;
  Eigen::VectorXd b_, y_, yd_, row_lo_, row_hi_;
};

}  // namespace itasc
