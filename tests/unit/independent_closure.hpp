#pragma once
// A reference for the tests of the review gaps: every position loop of a task closed by
// Gauss-Newton (the closed form of the laser features switched off) on the test's own
// LoopData, from the features' initial guesses or the last solution, with a tolerance of
// 1e-14 and a generous iteration cap. It shares no state with a Controller.

#include <vector>

#include "itasc/task/loop_closure.hpp"

namespace itasc::test {

class IndependentClosure {
 public:
  explicit IndependentClosure(const Task& task) : task_(task), rd_(task.robot) {
    task_.consistency.closed_form = false;  // Gauss-Newton for every loop
    task_.consistency.max_iterations = 100;
    task_.consistency.tolerance = 1e-14;
    for (int f = 0; f < task_.numFeatures(); ++f) loops_.emplace_back(task_, f);
    status_.assign(loops_.size(), LoopStatus::Converged);
  }

  /// Closes every loop at (q, chi_u), warm-started from its last solution (at first: the
  /// feature's initial guess). True if every loop converged with the laser's spot in front.
  bool close(const Eigen::VectorXd& q, const Eigen::VectorXd& chiu) {
    forwardKinematics(task_.robot, q, rd_);
    bool ok = true;
    for (int f = 0; f < task_.numFeatures(); ++f) {
      LoopData& L = loops_[static_cast<std::size_t>(f)];
      L.jinv_valid = false;  // a fresh Newton step at every call
      status_[static_cast<std::size_t>(f)] = makeConsistent(task_, f, rd_, chiu, L);
      const bool closed = status_[static_cast<std::size_t>(f)] == LoopStatus::Converged ||
                          status_[static_cast<std::size_t>(f)] == LoopStatus::NearSingular;
      ok = ok && closed && !spotBehindSensor(task_.features[static_cast<std::size_t>(f)], L.chif);
    }
    return ok;
  }
  /// Back to the features' initial guesses.
  void restartFromInitialGuesses() {
    for (int f = 0; f < task_.numFeatures(); ++f)
      loops_[static_cast<std::size_t>(f)].chif = task_.features[static_cast<std::size_t>(f)].initial;
  }
  const Vector6& chif(int f) const { return loops_[static_cast<std::size_t>(f)].chif; }
  const LoopData& loop(int f) const { return loops_[static_cast<std::size_t>(f)]; }
  LoopStatus status(int f) const { return status_[static_cast<std::size_t>(f)]; }
  /// The outputs y of the task's constraints (eq. 15) at the last close(q, .).
  Eigen::VectorXd outputs(const Eigen::VectorXd& q) const {
    Eigen::VectorXd y(task_.numConstraints());
    for (int i = 0; i < task_.numConstraints(); ++i) {
      const Output& o = task_.constraints[static_cast<std::size_t>(i)].output;
      y[i] = o.kind == Output::Kind::Feature ? chif(o.feature)[o.coordinate] : q[o.joint];
    }
    return y;
  }

 private:
  Task task_;
  RobotData rd_;
  std::vector<LoopData> loops_;
  std::vector<LoopStatus> status_;
};

}  // namespace itasc::test
