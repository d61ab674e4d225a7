#pragma once
// The measurement model through the position loops (paper eq. 13, 28; MATH.md "Estimation"):
// each reading z_j is a function of the chi_f of one feature, z_j = g_j(chi_f), and chi_f is
// the solution of that feature's loop l(q, chi_f, chi_u) = 0. So, at a given q,
//
//   zhat_j(chi_u) = g_j(chi_f(q, chi_u)),
//   H_j = dz_j / dx = (dg_j / dchi_f) M_u,     M_u = J_vkc^-1 J_u  (eq. 20; estimated columns),
//   d2 z_j / dx2    by forward differences of H through the loops (the loops closed again at
//                   chi_u + h e_k, h = 1e-6), on the model's own scratch loops.
//
// Today g_j is the selection of one coordinate of chi_f, z_j = chi_f[c_j] (S chi_f, eq. 28: a
// laser distance is coordinate z of its VKC), so dg_j / dchi_f = e_{c_j}^T. This class is the
// one place where that is written: the estimation stage, the start-up batch and the Hessians
// all ask it.
//
// The model never owns the loops it reads: the caller closes them (LoopSet, with its warm
// starts) or asks `close` to, on any LoopData (a batch's stored cycles, sigma points). Every
// method may run many times per cycle, without allocation and without exceptions.

#include <vector>

#include "itasc/task/loop_closure.hpp"

namespace itasc {

/// Per feature: the coordinates of its chi_f that some reading of the task reads (bit i: coordinate i).
std::vector<std::uint8_t> measuredCoordinates(const Task& task);

class MeasurementModel {
 public:
  /// Configuration time: the readings of `task.measurements`, linearised over the chi_u
  /// coordinates `estimated` (the estimator's state, in order). Allocates the scratch loops of
  /// the Hessians. `task` must outlive the model.
  MeasurementModel(const Task& task, std::vector<int> estimated);

  int size() const { return static_cast<int>(task_.measurements.size()); }  ///< readings m
  int stateSize() const { return static_cast<int>(est_.size()); }            ///< states n
  const std::vector<int>& estimated() const { return est_; }
  /// The feature whose loop reading j reads.
  int feature(int j) const { return task_.measurements[static_cast<std::size_t>(j)].feature; }
  /// The coordinates of feature f's chi_f that some reading reads (bit i: coordinate i).
  std::uint8_t readCoordinates(int f) const { return read_[static_cast<std::size_t>(f)]; }
  /// True if state k enters the loop of feature f (an object chain of f holds coordinate est[k]).
  bool dependsOn(int k, int f) const {
    return depends_[static_cast<std::size_t>(k)][static_cast<std::size_t>(f)] != 0;
  }

  /// zhat_j = g_j(chi_f) of loops closed at (q, chi_u).
  double predict(int j, const std::vector<LoopData>& loops) const {
    const Measurement& m = task_.measurements[static_cast<std::size_t>(j)];
    return loops[static_cast<std::size_t>(m.feature)].chif[m.coordinate];
  }
  /// H_j (the n estimated columns) into h, from M_u of the same loops (loopJacobians, at least
  /// LoopParts::UncertaintyOnly, with the read coordinates in h_rows).
  void gradient(int j, const std::vector<LoopData>& loops, Eigen::VectorXd& h) const;
  /// Every prediction (if zhat is given) and H (m x n) from the loops.
  void linearize(const std::vector<LoopData>& loops, Eigen::VectorXd* zhat, Eigen::MatrixXd& H) const;

  /// Closes the loop of feature f at (q, chi_u), warm started from d.chif, and computes what H
  /// needs (loopJacobians with LoopParts::UncertaintyOnly). Precondition: forwardKinematics at q.
  /// Returns the worse of the two statuses.
  [[nodiscard]] LoopStatus close(int f, const RobotData& robot, const Eigen::VectorXd& chiu, LoopData& d) const;

  /// d2 z_j / dx2 for every reading into `hessian` ((m n) x n, rows [j n, (j + 1) n), exactly
  /// symmetric), from loops closed at (q, chi_u) with H = their linearisation: each state in
  /// turn moved by h = 1e-6, the loops that depend on it closed again from `loops` on the
  /// model's scratch, H differenced. chi_u is restored on return.
  void hessians(const RobotData& robot, Eigen::VectorXd& chiu, const std::vector<LoopData>& loops,
                const Eigen::MatrixXd& H, Eigen::MatrixXd& hessian);

 private:
  const Task& task_;
  std::vector<int> est_;
  std::vector<std::uint8_t> read_;          // per feature: coordinates read by the readings
  std::vector<std::vector<char>> depends_;  // depends_[k][f]: the loop of f involves state k
  std::vector<LoopData> scratch_;           // loops at perturbed chi_u, for the Hessians
  Eigen::MatrixXd H_plus_;
};

}  // namespace itasc
