#include "itasc/runtime/estimation_stage.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "itasc/error.hpp"
#include "itasc/estimation/make_estimator.hpp"

namespace itasc {

EstimationStage::EstimationStage(const Task& task, LoopSet& loops)
    : task_(task), loops_(loops), model_(task, task.estimatedIndices()) {
  const std::vector<int>& est = model_.estimated();
  const int ne = model_.stateSize(), nz = model_.size();
  x_vel_ = Eigen::VectorXd::Zero(ne);
  meas_.resize(nz, ne);
  for (int j = 0; j < nz; ++j) meas_.sigma[j] = task_.measurements[static_cast<std::size_t>(j)].sigma;
  if (ne == 0) return;
  Eigen::VectorXd mean(ne), fading(ne), noise(ne);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(ne, ne);
  for (int k = 0; k < ne; ++k) {
    const UncertaintyCoordinate& u = task_.uncertainty[static_cast<std::size_t>(est[static_cast<std::size_t>(k)])];
    mean[k] = u.value;
    P(k, k) = u.sigma * u.sigma;
    fading[k] = task_.fadingFactor(u.fading_group);
    noise[k] = u.model == UncertaintyModel::Constant ? 0.0 : u.process_noise;
    x_vel_[k] = u.model == UncertaintyModel::Velocity ? u.velocity : 0.0;
  }
  try {
    estimator_ = makeEstimator(mean, P, fading, noise, nz, task_.estimator);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("task '" + task_.name + "': estimator: " + e.what());
  }
  sigma_points_ = task_.estimator.type == EstimatorOptions::Type::Ukf;
  chif_at_mean_.assign(static_cast<std::size_t>(task_.numFeatures()), Vector6::Zero());
  if (task_.estimator.startup_batch > 0) {  // validateTask checked startupBatchProblem
    batch_ = std::make_unique<StartupBatch>(task_, model_, task_.estimator.startup_batch,
                                            task_.estimator.startup_batch_per_cycle, task_.estimator.gate);
    batch_->start(mean, P, task_.uncertaintyValues());
  }
}

void EstimationStage::takeMean(Eigen::VectorXd& chiu) const {
  const std::vector<int>& est = model_.estimated();
  for (std::size_t k = 0; k < est.size(); ++k) chiu[est[k]] = estimator_->mean()[static_cast<Eigen::Index>(k)];
}

void EstimationStage::predict(double dt, Eigen::VectorXd& chiu) {
  if (!estimator_ || !(dt > 0)) return;
  estimator_->predict(dt, x_vel_);
  takeMean(chiu);
}

bool EstimationStage::linearize(const Eigen::VectorXd& x, bool second_order, LinearizedMeasurements& out) {
  // The first evaluation of a cycle is at the mean the loops were closed at; a later one (the
  // iterated update) closes them again at x.
  if (!fresh_) {
    const std::vector<int>& est = model_.estimated();
    for (std::size_t k = 0; k < est.size(); ++k) (*chiu_)[est[k]] = x[static_cast<Eigen::Index>(k)];
    if (sigma_points_) {  // a sigma point: from the mean's chi_f, with its own status
      probe_status_ = CycleStatus{};
      const bool closed = loops_.closeFrom(chif_at_mean_, *robot_, *q_, *chiu_);
      loops_.jacobians(*robot_, probe_status_, LoopParts::UncertaintyOnly);
      if (!closed || isFailure(probe_status_.worst_loop)) {
        probe_failed_ = true;
        return false;
      }
    } else {
      loops_.consistency(*robot_, *q_, *chiu_, *st_);
      loops_.jacobians(*robot_, *st_, LoopParts::UncertaintyOnly);
      if (isFailure(st_->worst_loop)) return false;
    }
  } else if (sigma_points_) {
    for (std::size_t f = 0; f < chif_at_mean_.size(); ++f) chif_at_mean_[f] = loops_.loops()[f].chif;
  }
  fresh_ = false;
  model_.linearize(loops_.loops(), &out.zhat, out.H);
  if (second_order) model_.hessians(*robot_, *chiu_, loops_.loops(), out.H, out.hessian);
  return true;
}

void EstimationStage::correct(const RobotData& robot, const Eigen::VectorXd& q, const Eigen::VectorXd& z,
                              Eigen::VectorXd& chiu, CycleStatus& st) {
  if (!estimator_) return;
  const bool failed_before = isFailure(st.worst_loop);
  // A reading is used only if it is finite, within its range, and its model loop closed.
  for (int j = 0; j < model_.size(); ++j) {
    const Measurement& m = task_.measurements[static_cast<std::size_t>(j)];
    const double zj = j < z.size() ? z[j] : std::numeric_limits<double>::quiet_NaN();
    meas_.z[j] = zj;
    meas_.valid[j] = std::isfinite(zj) && zj >= m.min_range && zj <= m.max_range &&
                     !isFailure(loops_.status(m.feature));
  }
  robot_ = &robot;
  q_ = &q;
  chiu_ = &chiu;
  st_ = &st;
  fresh_ = true;
  probe_failed_ = false;
  st.estimator = estimator_->correct(*this, meas_);
  st.estimator.loop_failed = failed_before || isFailure(st.worst_loop);
  takeMean(chiu);
  if (sigma_points_ && !fresh_ && (probe_failed_ || (batch_ && batch_->active())))
    (void)loops_.closeFrom(chif_at_mean_, robot, q, chiu);  // the next consistency step starts there
  if (batch_ && batch_->active()) {  // the start-up batch: store this cycle, work on the pass
    batch_->record(q, meas_.z, meas_.valid, loops_.loops());
    if (batch_->work() && estimator_->restart(batch_->mean(), batch_->covariance())) {
      takeMean(chiu);
      loops_.jumped();  // a jump of chi_u, not the update's small change
      st.estimator.startup_batch = true;
    }
  }
}

void EstimationStage::reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance, Eigen::VectorXd& chiu) {
  if (!estimator_) return;
  estimator_->reset(mean, covariance);
  takeMean(chiu);
  if (batch_) batch_->start(mean, covariance, chiu);
}

}  // namespace itasc
