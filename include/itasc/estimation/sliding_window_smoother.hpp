#pragma once
// The sliding-window smoother (issue 12, item 4; docs/estimation.md "Sliding-window smoother"):
// moving-horizon estimation, a maximum-a-posteriori estimate over the readings of the last W
// cycles, Gauss-Newton passes re-linearising every reading in the window through its loops.
//
// Window: slots 0 (oldest) .. N-1 (newest, this cycle), N <= W; slot j holds the readings z_j
// of one cycle, taken at the state x_j, and the time step dt_j and known displacement
// d_j = v dt_j from slot j-1 (d_0, dt_0 unused). The arrival cost N(xbar_0, Pbar_0) is the
// prior of x_0 (all the readings that left the window, folded in).
//
// Cost, for the process model the EKF reads (estimator.hpp):
//   J = |x_0 - xbar_0|^2_{Pbar_0^-1} + sum_j sum_i (z_ji - h_ji(x_j))^2 / sigma_i^2
//       + sum_{j>0} |x_j - x_{j-1} - d_j|^2_{(Q dt_j)^-1}
// where a coordinate without process noise (constant, known velocity) has x_j = x_{j-1} + d_j
// exactly, and fading (lambda per fading_period) weights the information of a reading (and of
// the arrival cost) dt seconds old by lambda^(-dt / fading_period): fading is a weight on old
// readings, not a motion of the state.
//
// One Gauss-Newton pass, at the linearisation trajectory xlin_j (the last pass's result):
//   forward (the iterated Kalman filter over the window): predicted xp_j = xf_{j-1} + d_j,
//     Pp_j = Lambda_j Pf_{j-1} Lambda_j + Q dt_j (from xbar_0, Pbar_0 at j = 0); each reading
//     linearised at xlin_j through its loop (MeasurementFunction::linearizeKept): prediction
//     h(xlin_j) + H_j (x - xlin_j); sequential scalar updates (Joseph form) give xf_j, Pf_j;
//   backward (Rauch-Tung-Striebel): xs_{N-1} = xf_{N-1},
//     xs_j = xf_j + C_j (xs_{j+1} - xf_j - d_{j+1}),  C_j = Pf_j (Pf_j + Q dt_{j+1})^-1,
//     so a coordinate without process noise moves rigidly (C = I), and xlin_j <- xs_j.
// For a linear model the pass is the exact minimiser of J (Bell 1994, "The iterated Kalman
// smoother as a Gauss-Newton method"); the estimate is xf_{N-1} and its covariance Pf_{N-1},
// the newest block of the inverse Gauss-Newton Hessian of J (the marginal of the newest state).
//
// Arrival cost: when the window is full, the oldest slot leaves it: its readings are folded
// into the prior by one EKF update linearised at that slot's current estimate xlin_0 (the
// standard EKF arrival-cost update of moving-horizon estimation, Rao, Rawlings & Mayne 2003),
// gated like the passes, then predicted to the next slot's time. An update that would leave
// Pbar not positive definite is not taken (the prior is only predicted).
//
// Bounded work per cycle: at most W slots, `iterations` passes (each W loop closures per
// feature, W n x n solves), one fold-in. Gating as the EKF's: a reading with nu^2 / S > gate
// against its predicted covariance is left out of the pass (no lock-out: the divergence
// monitor is the remedy for a filter that gates everything). A reading whose loop has no
// physical solution at its linearisation point (zhat NaN) is left out of that pass, and of the
// fold-in; a slot with no reading left is a pure prediction. A pass whose covariances are not
// finite and positive definite is undone (the last good trajectory and estimate kept,
// update_rejected). The report counts the newest slot's readings (used, gated, skipped, nis)
// of the last pass. No second-order terms (the passes re-linearise instead).
// Configuration allocates; predict, correct, restart do not allocate and do not throw.

#include <vector>

#include <Eigen/Cholesky>

#include "itasc/estimation/estimator.hpp"

namespace itasc {

class SlidingWindowSmoother final : public Estimator {
 public:
  /// As ExtendedKalmanFilter's, with options.window (>= 1 cycles) and options.iterations
  /// (>= 1 passes per cycle). Throws std::invalid_argument on bad sizes or values.
  SlidingWindowSmoother(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                        const Eigen::VectorXd& fading_factor, const Eigen::VectorXd& process_noise,
                        int max_measurements, const EstimatorOptions& options);

  /// Accumulates dt and v dt until the next correct() (a slot's step); with an empty window
  /// the prior itself is predicted. mean() and covariance() are the predicted ones.
  void predict(double dt, const Eigen::VectorXd& velocity) override;
  /// Appends this cycle's readings as the newest slot (MeasurementFunction::keep), folds the
  /// oldest into the arrival cost if the window is full, runs the passes. Without a history in
  /// h (keep false) it works as a window of one slot evaluated by h.linearize.
  EstimatorReport correct(MeasurementFunction& h, LinearizedMeasurements& m) override;
  double secondOrderRatio() const override { return 0.0; }
  const Eigen::MatrixXd& unseenDirections(int& count) const override {
    count = 0;
    return unseen_;
  }
  const Eigen::VectorXd& mean() const override { return x_; }
  const Eigen::MatrixXd& covariance() const override { return P_; }
  void reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) override;
  /// Empties the window; (mean, covariance) becomes the arrival cost at the current time.
  bool restart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) override;
  const char* name() const override { return "smoother"; }
  int windowSlots() const override { return window_; }
  bool locksOutGating() const override { return false; }  // no lock-out: the monitor watches the gating

  /// Readings' cycles in the window (N), its capacity (W).
  int size() const { return count_; }
  /// The arrival cost: prior mean and covariance of the oldest slot's state.
  const Eigen::VectorXd& arrivalMean() const { return x0_; }
  const Eigen::MatrixXd& arrivalCovariance() const { return P0_; }
  /// Slot j (0: oldest) of the window: its history slot (MeasurementFunction::keep), its
  /// state estimate (the linearisation point of the next pass), readings, their validity,
  /// and its time step and displacement from slot j-1.
  int historySlot(int j) const { return ring(j); }
  const Eigen::VectorXd& slotEstimate(int j) const { return xlin_[static_cast<std::size_t>(ring(j))]; }
  Eigen::VectorXd slotReadings(int j) const { return z_.col(ring(j)); }
  Eigen::VectorXi slotValid(int j) const { return valid_.col(ring(j)); }
  double slotDt(int j) const { return dt_[static_cast<std::size_t>(ring(j))]; }
  const Eigen::VectorXd& slotDisplacement(int j) const { return disp_[static_cast<std::size_t>(ring(j))]; }
  /// Readings the last pass used, over the whole window.
  int lastPassUsed() const { return pass_used_; }

 private:
  int ring(int j) const { return (head_ + j) % window_; }
  /// x <- x + d, P <- Lambda(dt) P Lambda(dt) + Q dt.
  void propagate(double dt, const Eigen::VectorXd& d, Eigen::VectorXd& x, Eigen::MatrixXd& P);
  /// Sequential scalar updates of (x, P) with the readings of `lin` linearised at xl (lin.zhat
  /// = h(xl), lin.H), the readings of history slot `slot`, gated; counts into rep. False if P is not finite
  /// and positive definite after.
  bool update(const LinearizedMeasurements& lin, const Eigen::VectorXd& xl, int slot, Eigen::VectorXd& x,
              Eigen::MatrixXd& P, EstimatorReport& rep);
  /// Evaluates slot s at x into lin_ (the history, or h.linearize for the current cycle when
  /// the function keeps none).
  bool linearizeSlot(MeasurementFunction& h, int s, const Eigen::VectorXd& x);
  void foldOldest(MeasurementFunction& h);
  /// One Gauss-Newton pass; false (nothing changed) if a covariance failed.
  bool pass(MeasurementFunction& h, EstimatorReport& newest);
  bool symmetricPositiveDefinite(Eigen::MatrixXd& P);

  EstimatorOptions opt_;
  int window_ = 1, count_ = 0, head_ = 0, pass_used_ = 0;
  bool history_ = true;
  Eigen::VectorXd fading_, q_, lambda_, x_, x0_, pending_disp_, dx_, k_, h_, ph_, tmp_v_, x_before_;
  Eigen::MatrixXd P_, P0_, tmp_m_, unseen_;
  double pending_dt_ = 0.0, last_dt_ = -1.0;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  LinearizedMeasurements lin_;
  // Per history slot (ring buffer of window_ slots).
  std::vector<Eigen::VectorXd> xlin_, xf_, disp_;
  std::vector<Eigen::MatrixXd> Pf_;
  std::vector<double> dt_;
  Eigen::MatrixXd z_;      // m x W
  Eigen::MatrixXi valid_;  // m x W
};

}  // namespace itasc
