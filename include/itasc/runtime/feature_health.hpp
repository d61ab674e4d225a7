#pragma once
// Per-feature health (docs/design.md "When a loop breaks"): a loop that fails takes only its
// own feature's constraints and measurements out of the cycle; the solver runs with the rest
// at unchanged priorities and weights, through the rows' active mask.
//
// The states of a feature, after the cycle's last consistency step:
//   ok           its loop closed physically and cleanly; its rows and readings count
//   degraded     its loop closed physically, but near a singularity or not fully converged,
//                or a reading of it timed out (on_timeout: drop_measurement)
//   dropped      its loop has no physical solution and nothing steers it back (a kind without
//                a re-acquisition extension, a feature without constraints, or one where the
//                extension does not apply), or a reading timed out with on_timeout:
//                drop_feature: its rows and readings are out
//   re-acquiring its loop is lost and its kind's recovery output (FeatureKind::recovery) is
//                its only constraint, in the row of its first constraint at its highest
//                priority (that row's weight and gain): y_r -> y_r*, b = K_p (y_r* - y_r) +
//                B chiudot; its other rows and its readings are out
//   held         its loop is lost with on_loss: hold, or the robot holds (below) while it was
//                being served: the robot stops (a controlled stop, SafetyFilter)
// A served feature is lost when its loop has no physical solution, or when it closes near a
// singularity or not fully converged where its kind's recovery output applies (a laser beam
// about to graze its surface: the spot's coordinates, and its constraints' rows, grow without
// bound at the silhouette; the recovery row is smooth there).
// A lost feature re-enters, rows and readings, once its loop has closed physically with its
// target in view (FeatureKind::targetInView) for runtime.reacquire_time without a break; its
// rows then rejoin their paths from where the spot is over runtime.rejoin_time at least, and no
// faster than runtime.rejoin_speed along the surface. The
// robot holds while a lost feature has on_loss: hold, a feature of runtime.required is not ok
// or degraded, or a measurement with on_timeout: hold has timed out.
// Readings of a feature count in a cycle only if it was ok or degraded at the last cycle and
// its loop did not fail at this one. Configuration allocates; the cycle's methods do not.

#include <cstdint>
#include <vector>

#include "itasc/runtime/loop_set.hpp"
#include "itasc/runtime/task_rows.hpp"

namespace itasc {

enum class FeatureState : std::uint8_t { Ok, Degraded, Dropped, Reacquiring, Held };
const char* toString(FeatureState s);
/// Served: the feature's own constraints and readings count (ok, degraded).
inline bool isServed(FeatureState s) { return s == FeatureState::Ok || s == FeatureState::Degraded; }

/// Why a feature is not served.
enum class LossCause : std::uint8_t { None, Loop, BehindSensor, Watchdog, RobotHeld };
const char* toString(LossCause c);

class FeatureHealth {
 public:
  /// Configuration time. `task` must outlive the object.
  explicit FeatureHealth(const Task& task);

  /// Before the estimator's update: which features' readings may count (readable()): a served
  /// feature's where its model loop did not fail; a lost one's (re-acquiring, dropped) as soon
  /// as its model loop closes physically at the estimate (converged, spot in front of the
  /// sensor), before the feature's constraints re-enter: a reading that the model explains is
  /// information, and the readings are what moves a wrong estimate back to where the feature's
  /// target is in view again.
  void beforeCorrection(const LoopSet& loops);
  const std::vector<std::uint8_t>& readable() const { return readable_; }

  /// After the cycle's last consistency step and Jacobians at time t: every feature's state.
  /// `timed_out[j]`: measurement j has had no usable reading for longer than the watchdog's
  /// timeout (nullptr: none).
  void update(double t, const LoopSet& loops, TaskRows& rows, const std::uint8_t* timed_out);
  /// The rows of the features that are not served: out of the mask, and the recovery rows of
  /// the re-acquiring ones in their primary rows. Call after TaskRows::assemble. Returns true
  /// when the set of rows that count changed (a transition: the SafetyFilter's ramp starts).
  bool applyToRows(const RobotData& robot, const LoopSet& loops, const Eigen::VectorXd& chiu_dot, TaskRows& rows);

  /// The robot holds (a controlled stop): see the header.
  bool hold() const { return hold_; }
  /// Feature f's state as reported: held for a served feature while the robot holds.
  FeatureState state(int f) const {
    const FeatureState s = state_[static_cast<std::size_t>(f)];
    return hold_ && isServed(s) ? FeatureState::Held : s;
  }
  /// Why feature f is not served: RobotHeld for a feature of its own served that state() reports
  /// held because the robot holds for another reason (the same rule as state()).
  LossCause cause(int f) const {
    const std::size_t k = static_cast<std::size_t>(f);
    return hold_ && isServed(state_[k]) ? LossCause::RobotHeld : cause_[k];
  }
  /// The loop status that made feature f lost (LossCause::Loop).
  LoopStatus lostStatus(int f) const { return lost_status_[static_cast<std::size_t>(f)]; }
  /// The recovery output of a re-acquiring feature at the last applyToRows.
  const RecoveryOutput& recovery(int f) const { return recovery_[static_cast<std::size_t>(f)]; }
  /// Features not served at the last update.
  int lostCount() const { return lost_count_; }
  /// Per constraint row, at the last applyToRows: 1 where the row is its own constraint and is
  /// served (a joint's row, or a served feature's), 0 where it is masked out or carries a
  /// recovery output. The SafetyFilter's ramp leaves the rows served across a transition alone.
  const std::vector<std::uint8_t>& servedRows() const { return served_rows_; }

 private:
  /// Feature f's loop is physically closed at this cycle.
  bool closed(const LoopSet& loops, int f) const;
  /// The feature's target spot (chi_f with its constraints' targets at t) is in view.
  bool targetInView(const LoopSet& loops, const TaskRows& rows, int f, double t);

  const Task& task_;
  std::vector<FeatureState> state_;
  std::vector<LossCause> cause_;
  std::vector<LoopStatus> lost_status_;
  std::vector<double> closed_since_;           // re-entry: time since which the loop closed (NaN: not)
  std::vector<std::vector<int>> rows_of_;      // per feature: its constraint rows
  std::vector<int> primary_row_;               // per feature: the row a recovery output takes (-1: none)
  std::vector<std::uint8_t> readable_, required_, timeout_drop_, timeout_degrade_;
  std::vector<std::uint8_t> masked_;           // per feature: its rows as they were last set in the mask (1: out)
  std::vector<std::uint8_t> recovering_;       // per feature: its recovery row is in
  std::vector<std::uint8_t> served_rows_;      // per row: see servedRows()
  std::vector<RecoveryOutput> recovery_;
  RecoveryOutput probe_;  // update()'s test of whether a recovery output applies
  Matrix6X jq_, ju_;                           // recovery rows' scratch
  Eigen::VectorXd aq_, au_;
  Vector6 target_;
  bool hold_ = false;
  int lost_count_ = 0;
};

}  // namespace itasc
