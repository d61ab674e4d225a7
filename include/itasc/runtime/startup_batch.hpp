#pragma once
// The start-up batch: Gauss-Newton on the maximum a posteriori estimate of the (constant)
// estimated chi_u given the prior and every reading of the first `samples` cycles, each
// reading re-linearised through the loops at the latest estimate (docs/estimation.md,
// "Start-up batch").
//
// Why: an EKF linearises each reading once, at the estimate of its own cycle. Far from the
// truth (the paper's initial errors) the first readings are linearised where the measurement
// model is strongly non-linear (the barrel's y_u seen through a grazing beam: d2z/dy_u2 >= 1/R)
// and the covariance collapses over a thousand such readings before the estimate has moved:
// an overconfident filter. The batch revisits every stored reading at the current estimate, so
// no reading keeps its first, poor linearisation.
//
// How, with bounded work per cycle: the readings of each cycle (q, z, validity, and chi_f of
// each loop as the warm start of its consistency step) are stored. A pass is one Gauss-Newton
// iteration at the linearisation point x_lin (the previous pass's result; the prior mean for
// the first):
//
//   Lambda = P0^-1 + sum_k h_k^T h_k / sigma^2,   g = P0^-1 (x0 - x_lin) + sum_k h_k^T (z_k - h(x_lin))_k / sigma^2,
//   x = x_lin + Lambda^-1 g,   P = Lambda^-1,
//
// with h(x_lin) and h_k from the consistency step and Jacobians of the sample's loops at
// (q_k, x_lin). A pass works through at most `per_cycle` samples per cycle and chases the end
// of the store, so it ends with the newest reading; its result (x, P) replaces the filter's
// mean and covariance (the filter's own updates since the pass began are of readings the pass
// holds) and is the next pass's x_lin. Passes follow each other until the store holds
// `samples` readings; the pass that starts then is the last, and the filter carries on from
// its result. Readings whose standardised residual exceeds the filter's gate (against the
// last pass's covariance) are left out of a pass, as are readings of a loop that does not close.
//
// (A Levenberg-Marquardt safeguard, a pass accepted only where the cost over the last pass's
// readings went down, was tried and made things worse: on 50 full-prior runs of
// fig3_plane_barrel_no_fading, 94% success against 98%, and four overconfident runs.)
//
// Only for constant estimated coordinates without fading (the MAP of a static parameter);
// validateTask checks that. The readings' predictions and H come from the MeasurementModel,
// the one the filter uses. No allocation, no exceptions after construction.

#include <vector>

#include "itasc/task/measurement_model.hpp"

namespace itasc {

class StartupBatch {
 public:
  /// Configuration time: storage for `samples` readings and the margin the last pass needs.
  /// The state is model.estimated(); `task` and `model` must outlive the batch.
  StartupBatch(const Task& task, const MeasurementModel& model, int samples, int per_cycle, double gate);

  /// Begins (again) from a prior, with chi_u holding the known coordinates' values.
  void start(const Eigen::VectorXd& prior_mean, const Eigen::MatrixXd& prior_covariance, const Eigen::VectorXd& chiu);
  bool active() const { return active_; }
  /// Stores one cycle: joint positions, readings (NaN: none), which readings the filter may
  /// use, and the loops (their chi_f: the warm starts).
  void record(const Eigen::VectorXd& q, const Eigen::VectorXd& z, const Eigen::VectorXi& valid,
              const std::vector<LoopData>& loops);
  /// Works through up to per_cycle samples. True when a pass ended with a usable result:
  /// mean() and covariance() hold its x and P.
  bool work();
  const Eigen::VectorXd& mean() const { return x_lin_; }
  const Eigen::MatrixXd& covariance() const { return P_; }
  int passes() const { return passes_; }
  int stored() const { return count_; }
  /// Readings that entered the last finished pass (valid, loop closed, within the gate).
  int readingsUsed() const { return last_used_; }

 private:
  void beginPass();
  void process(int k);
  bool finishPass();

  const Task& task_;
  const MeasurementModel& model_;
  const std::vector<int>& est_;  // the model's states
  int samples_ = 0, per_cycle_ = 0, capacity_ = 0;
  double gate_ = 16.0;
  int count_ = 0, next_ = 0, passes_ = 0, used_ = 0, last_used_ = 0;
  bool active_ = false, last_pass_ = false;
  std::vector<Eigen::VectorXd> q_;
  Eigen::MatrixXd z_;      // nz x capacity
  Eigen::MatrixXi valid_;  // nz x capacity
  std::vector<Eigen::Matrix<double, 6, Eigen::Dynamic>> chif_;  // per loop, 6 x capacity
  Eigen::VectorXd x0_, x_lin_, g_, dx_, h_, ph_, chiu_lin_;
  Eigen::MatrixXd P0inv_, Lambda_, P_, P_gate_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  RobotData rd_;
  std::vector<LoopData> loops_;
  std::vector<char> loop_ok_;
};

}  // namespace itasc
