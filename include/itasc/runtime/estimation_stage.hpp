#pragma once
// The estimation stage of the cycle (paper section V, eq. 26-28; docs/estimation.md): the
// estimator of the estimated chi_u, its measurement model through the position loops, and the
// start-up batch.
//
//   predict(dt)   the estimator's time update; chi_u takes its mean
//   correct(z)    which readings count (finite, within range, their model loop closed), the
//                 estimator's update, which evaluates the model where it needs (at its mean,
//                 and, iterating, at each new mean: the loops closed there by the LoopSet),
//                 the divergence monitor (a detection restarts the estimate around its mean
//                 with the prior covariance), then the start-up batch, whose finished pass
//                 replaces the estimate
//
// The stage is the estimator's MeasurementFunction: h(x) at the current loops when x is the
// chi_u they were closed at, else the loops closed again at x. The estimator is built by
// makeEstimator from `estimator.type` and held through the Estimator interface. For the UKF,
// whose sigma points lie far from the mean, a point is evaluated on the stage's own scratch
// loops: only the loops that a usable reading reads and that depend on a state the point
// moves are closed, each from the chi_f of the mean; the cycle's loops, warm starts and status
// are left as they were at the mean. The readings of a loop without a physical solution at the
// point are NaN there (the filter shrinks its spread, or leaves those readings out). The same
// scratch evaluation serves every estimator that evaluates away from its mean
// (Estimator::evaluatesAwayFromMean: the UKF, the particle filter, the multi-hypothesis start;
// re-read each cycle, so a hand-over to the EKF returns to the cycle's loops). For the particle
// filter, where only the readings are asked for (MeasurementFunction::evaluate) and a laser
// loop's readings read its distance alone, a particle's distance comes from the ray cast alone
// (laserDistanceAt); the UKF's sigma points keep the full closure.
// For the sliding-window smoother the stage keeps a history (MeasurementFunction::keep) of
// Estimator::windowSlots() slots: each cycle's robot pose and each loop's chi_f; a kept slot
// is evaluated again at any x on the stage's window loops, closed from the slot's last
// solution (which they update), only the loops a usable reading of the slot reads; a loop
// without a physical solution there gives NaN readings (the smoother leaves them out).
// Configuration allocates; the cycle's methods are allocation-free and do not throw.

#include <memory>
#include <vector>

#include "itasc/estimation/estimator.hpp"
#include "itasc/runtime/cycle_status.hpp"
#include "itasc/runtime/divergence_monitor.hpp"
#include "itasc/runtime/loop_set.hpp"
#include "itasc/runtime/startup_batch.hpp"
#include "itasc/task/measurement_model.hpp"

namespace itasc {

class EstimationStage final : private MeasurementFunction {
 public:
  /// Configuration time: builds the estimator from the task's estimated coordinates (prior:
  /// their value and sigma) and `estimator.*` options, and the start-up batch if configured.
  /// With no estimated coordinate the stage does nothing. Throws ConfigError.
  EstimationStage(const Task& task, LoopSet& loops);

  bool active() const { return estimator_ != nullptr; }
  /// Per feature, whether its readings may count (FeatureHealth::readable; nullptr: all).
  /// The mask must outlive the stage.
  void setReadable(const std::uint8_t* readable) { readable_ = readable; }
  /// Time update over dt; the estimated entries of chi_u take the mean.
  void predict(double dt, Eigen::VectorXd& chiu);
  /// Measurement update with readings z at (q, chi_u), the loops closed there with M_u current.
  /// chi_u takes the new mean (the loops are left at the last chi_u the model was evaluated at).
  void correct(const RobotData& robot, const Eigen::VectorXd& q, const Eigen::VectorXd& z,
               Eigen::VectorXd& chiu, CycleStatus& st);
  /// Between cycles: the estimate of chi_u[u] moved by delta, the covariance kept (no
  /// allocation); false if u is not estimated.
  bool offset(int u, double delta, Eigen::VectorXd& chiu);
  /// Configuration time: restarts from another prior; chi_u takes its mean.
  void reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance, Eigen::VectorXd& chiu);

  const Estimator* estimator() const { return estimator_.get(); }
  Estimator* estimator() { return estimator_.get(); }
  const LinearizedMeasurements& linearization() const { return meas_; }
  const StartupBatch* startupBatch() const { return batch_.get(); }
  const MeasurementModel& model() const { return model_; }
  /// chi_u indices of the estimator's states.
  const std::vector<int>& estimatedIndices() const { return model_.estimated(); }

 private:
  bool linearize(const Eigen::VectorXd& x, bool second_order, LinearizedMeasurements& out) override;
  void takeMean(Eigen::VectorXd& chiu) const;

  const Task& task_;
  LoopSet& loops_;
  MeasurementModel model_;
  std::unique_ptr<Estimator> estimator_;
  bool sigma_points_ = false;            // the estimator evaluates away from its mean (UKF, particles, hypotheses)
  /// UKF: the readings at a sigma point x on the scratch loops; with `with_h`, H as well.
  bool evaluateSigmaPoint(const Eigen::VectorXd& x, bool with_h, LinearizedMeasurements& out);
  bool evaluate(const Eigen::VectorXd& x, LinearizedMeasurements& out) override;
  /// The smoother's history (Estimator::windowSlots): this cycle's pose and warm starts kept
  /// in a slot; a kept slot's readings evaluated at x on the window's scratch loops.
  bool keep(int slot) override;
  bool linearizeKept(int slot, const Eigen::VectorXd& x, LinearizedMeasurements& out) override;
  std::vector<RobotData> window_robot_;                           // per slot: the pose
  std::vector<Eigen::Matrix<double, 6, Eigen::Dynamic>> window_chif_;  // per loop: 6 x slots, warm starts
  std::vector<LoopData> window_loops_;                            // scratch loops of a kept slot
  std::vector<char> window_ok_;                                   // per loop: closed physically at x
  Eigen::VectorXd window_chiu_;                                   // chi_u at the evaluated x
  std::vector<LoopData> sigma_loops_;    // UKF: the loops at a sigma point (scratch)
  std::vector<char> moved_;              // UKF: per loop, 0 as at the mean, 1 closed at the point, 2 no solution there
  std::vector<char> distance_only_;      // per loop: a laser loop whose readings read its distance only (ray cast)
  Eigen::VectorXd x_mean_, h_row_;       // UKF: the mean of this cycle; one row of H
  std::unique_ptr<StartupBatch> batch_;
  DivergenceMonitor monitor_;
  Eigen::MatrixXd prior_covariance_;  // the task's prior: what a restart after divergence takes
  Eigen::VectorXd restart_mean_;
  Eigen::MatrixXd restart_covariance_;
  LinearizedMeasurements meas_;
  Eigen::VectorXd x_vel_;  // known velocities of the states (eq. 27)
  // What the model needs while correct() runs (the estimator calls linearize within it).
  const RobotData* robot_ = nullptr;
  const Eigen::VectorXd* q_ = nullptr;
  Eigen::VectorXd* chiu_ = nullptr;
  CycleStatus* st_ = nullptr;
  bool fresh_ = false;  // the loops are at the mean the estimator holds
  const std::uint8_t* readable_ = nullptr;
};

}  // namespace itasc
