#pragma once
// The task's position loops, one per feature, and their warm starts: the consistency step of
// the cycle (paper section V; eq. 16, 19, 20, 26) as one object.
//
// consistency(q, chi_u) closes every loop at (q, chi_u). Before Gauss-Newton, chi_f moves by
// M_q dq + M_u dchi_u (eq. 20, 26) for the change of q (measured, encoder-differenced) and of
// chi_u (the estimator's update, a moving object) since the loops were last closed, so that it
// starts within O(|dq|^2 + |dchi_u|^2) of the solution, plus the second-order remainder of the
// last q-only warm start for a similar motion (O(|dq|^3)). A loop solved in closed form needs
// none of this. The warm starts' invariants:
//  * M_u dchi_u only while M_u is of the last closure (jacobians() ran since it, uncertainty_fresh_)
//    and only for loops whose last Jacobians did not fail (mu_valid_);
//  * M_q dq only with M_q of a LoopParts::All call that did not fail (mq_valid_);
//  * a warm start after which Gauss-Newton fails is retried from chi_f as it was;
//  * after a jump of chi_u (a restart of the estimate) no M_u warm start (jumped()).
// Configuration allocates; every method after it is allocation-free and does not throw.

#include <vector>

#include "itasc/runtime/cycle_status.hpp"
#include "itasc/task/loop_closure.hpp"

namespace itasc {

class LoopSet {
 public:
  /// Configuration time: one workspace per feature. `constrained[f]`, `measured[f]`: the
  /// coordinates of feature f that the task rows and the measurements read (bit i:
  /// coordinate i); a loop closed in closed form computes only those rows of M_q and M_u.
  LoopSet(const Task& task, const std::vector<std::uint8_t>& constrained, const std::vector<std::uint8_t>& measured);

  /// Configuration time: closes every loop at (q of `robot`, chi_u) from the features' initial
  /// guesses, with up to 100 iterations. Throws ConfigError naming the feature if one does not
  /// close physically.
  void closeInitial(const RobotData& robot, const Eigen::VectorXd& q, const Eigen::VectorXd& chiu);
  /// The same for a restart from another estimate: false if some loop does not close physically
  /// (the model has no solution at q, e.g. a laser inside the estimated barrel).
  bool closeFromInitialGuesses(const RobotData& robot, const Eigen::VectorXd& q, const Eigen::VectorXd& chiu);
  /// The same from given chi_f, one per loop (a saved state).
  bool closeFrom(const std::vector<Vector6>& chif, const RobotData& robot, const Eigen::VectorXd& q,
                 const Eigen::VectorXd& chiu);

  /// The consistency step at (q, chi_u); statuses into st (worst loop) and status(f).
  void consistency(const RobotData& robot, const Eigen::VectorXd& q, const Eigen::VectorXd& chiu, CycleStatus& st);
  /// J_q, J_u, M_q, M_u of every loop at its current state (J_q, M_q only for LoopParts::All);
  /// statuses and spots behind their sensors into st.
  void jacobians(const RobotData& robot, CycleStatus& st, LoopParts parts = LoopParts::All);
  /// chi_u jumped (not the update's small change): the next consistency step takes no M_u warm start.
  void jumped() { uncertainty_fresh_ = false; }
  /// The closure before the estimator's update may leave the closed-form angles as they were
  /// where no reading reads one (the update reads the read coordinates and the Jacobians only).
  void deferUnreadAngles(bool defer);

  const std::vector<LoopData>& loops() const { return loops_; }
  const LoopData& loop(int f) const { return loops_[static_cast<std::size_t>(f)]; }
  /// Status of feature f's loop at the last consistency step.
  LoopStatus status(int f) const { return status_[static_cast<std::size_t>(f)]; }

 private:
  void closeOne(std::size_t k, const RobotData& robot, const Eigen::VectorXd& chiu, bool move_q, bool move_u, CycleStatus& st);

  const Task& task_;
  std::vector<LoopData> loops_;
  bool all_closed_form_ = true;          // every loop solved in closed form: no warm starts
  std::vector<char> angles_read_;        // per loop: a measurement reads an angle of its chi_f
  std::vector<LoopStatus> status_;       // of the last consistency step, per feature
  // Warm-start state (see the invariants above).
  Eigen::VectorXd chiu_consistent_, dchiu_;  // chi_u of the last consistency step; its change since
  bool uncertainty_fresh_ = false;           // jacobians() ran since that consistency step
  Eigen::VectorXd q_consistent_, dq_, dq_last_;  // q of the last consistency step; change; that of the last q-only warm start
  std::vector<char> mu_valid_, mq_valid_;     // per loop: its last Jacobians (All for M_q) did not fail
  std::vector<Vector6> chif_unwarmed_;        // per loop: chi_f before the warm start
  std::vector<Vector6> q_remainder_;          // per loop: chi_f - (chi_f before + M_q dq) of the last q-only warm start
  std::vector<char> q_remainder_valid_;
  Vector6 dchif_, dchif_q_;                   // a warm start's step; its M_q dq part
};

}  // namespace itasc
