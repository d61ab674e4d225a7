#include "itasc/runtime/estimation_stage.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "itasc/error.hpp"
#include "itasc/estimation/make_estimator.hpp"
#include "itasc/task/feature_kind.hpp"
#include "itasc/task/laser_closure.hpp"

namespace itasc {

EstimationStage::EstimationStage(const Task& task, LoopSet& loops)
    : task_(task),
      loops_(loops),
      model_(task, task.estimatedIndices()),
      monitor_(task.estimator.divergence_window, task.estimator.divergence_probability) {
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
  prior_covariance_ = P;
  restart_covariance_ = P;
  restart_mean_ = mean;
  try {
    estimator_ = makeEstimator(mean, P, fading, noise, nz, task_.estimator);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("task '" + task_.name + "': estimator: " + e.what());
  }
  sigma_points_ = estimator_->evaluatesAwayFromMean();
  if (estimator_->mayEvaluateAwayFromMean()) {
    for (int f = 0; f < task_.numFeatures(); ++f) {
      sigma_loops_.emplace_back(task_, f);
      sigma_loops_.back().h_rows = loops_.loop(f).h_rows;  // the rows the readings read
      // Readings of the laser distance alone: a particle's readings by the ray cast alone (the
      // particle filter only: the UKF's sigma points keep the full closure, and its results).
      const FeatureKind* kind = task_.features[static_cast<std::size_t>(f)].kind;
      distance_only_.push_back(task_.estimator.type == EstimatorOptions::Type::Particle &&
                               sigma_loops_.back().closed_form &&
                               (kind == &laserOnPlaneKind() || kind == &laserOnCylinderKind()) &&
                               model_.readCoordinates(f) == (1u << 5));
    }
    moved_.assign(sigma_loops_.size(), 0);
    x_mean_.setZero(ne);
    h_row_.setZero(ne);
  }
  if (const int slots = estimator_->windowSlots(); slots > 0) {  // the smoother's history
    window_robot_.assign(static_cast<std::size_t>(slots), RobotData(task_.robot));
    for (int f = 0; f < task_.numFeatures(); ++f) {
      window_chif_.emplace_back(6, slots);
      window_chif_.back().setZero();
      window_loops_.emplace_back(task_, f);
      window_loops_.back().h_rows = loops_.loop(f).h_rows;
    }
    window_ok_.assign(static_cast<std::size_t>(task_.numFeatures()), 0);
    window_chiu_ = task_.uncertaintyValues();
    if (h_row_.size() != ne) h_row_.setZero(ne);
  }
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
  if (!fresh_ && sigma_points_) return evaluateSigmaPoint(x, true, out);
  if (!fresh_) {
    const std::vector<int>& est = model_.estimated();
    for (std::size_t k = 0; k < est.size(); ++k) (*chiu_)[est[k]] = x[static_cast<Eigen::Index>(k)];
    loops_.consistency(*robot_, *q_, *chiu_, *st_);
    loops_.jacobians(*robot_, *st_, LoopParts::UncertaintyOnly);
    if (isFailure(st_->worst_loop)) return false;
  } else if (sigma_points_) {
    x_mean_ = x;
  }
  fresh_ = false;
  model_.linearize(loops_.loops(), &out.zhat, out.H);
  if (second_order) model_.hessians(*robot_, *chiu_, loops_.loops(), out.H, out.hessian);
  return true;
}

bool EstimationStage::evaluate(const Eigen::VectorXd& x, LinearizedMeasurements& out) {
  if (!fresh_ && sigma_points_) return evaluateSigmaPoint(x, false, out);
  return linearize(x, false, out);
}

bool EstimationStage::evaluateSigmaPoint(const Eigen::VectorXd& x, bool with_h, LinearizedMeasurements& out) {
  const std::vector<int>& est = model_.estimated();
  for (std::size_t k = 0; k < est.size(); ++k) (*chiu_)[est[k]] = x[static_cast<Eigen::Index>(k)];
  for (auto& m : moved_) m = 0;
  for (int j = 0; j < model_.size(); ++j) {  // the loops some reading to use reads, that the point moves
    if (!out.valid[j]) continue;
    const int f = model_.feature(j);
    for (Eigen::Index k = 0; k < x.size(); ++k)
      if (x[k] != x_mean_[k] && model_.dependsOn(static_cast<int>(k), f)) moved_[static_cast<std::size_t>(f)] = 1;
  }
  for (int f = 0; f < task_.numFeatures(); ++f) {
    const std::size_t fi = static_cast<std::size_t>(f);
    if (!moved_[fi]) continue;
    const LoopData& L = loops_.loop(f);
    LoopData& S = sigma_loops_[fi];
    S.chif = L.chif;  // from the mean's solution (its branch), not from the last point's
    if (!with_h && distance_only_[fi]) {  // the distance by the ray cast (laserDistanceAt)
      S.chif[5] = laserDistanceAt(task_, f, *robot_, *chiu_, S);
      if (!std::isfinite(S.chif[5])) moved_[fi] = 2;
      continue;
    }
    S.Jinv = L.Jinv;
    S.jinv_valid = L.jinv_valid;
    const LoopStatus s = with_h ? model_.close(f, *robot_, *chiu_, S) : makeConsistent(task_, f, *robot_, *chiu_, S);
    if (isFailure(s) || !closedPhysically(task_.features[fi], s, S.chif)) moved_[fi] = 2;  // no model here
  }
  // Readings of a loop the point does not move: as at the mean; of a loop without a physical
  // solution at the point: NaN (no value).
  for (int j = 0; j < model_.size(); ++j) {
    const char m = moved_[static_cast<std::size_t>(model_.feature(j))];
    if (m == 2) {
      out.zhat[j] = std::numeric_limits<double>::quiet_NaN();
      if (with_h) out.H.row(j).setConstant(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    const std::vector<LoopData>& loops = m ? sigma_loops_ : loops_.loops();
    out.zhat[j] = model_.predict(j, loops);
    if (!with_h) continue;
    model_.gradient(j, loops, h_row_);
    out.H.row(j) = h_row_.transpose();
  }
  return true;
}

bool EstimationStage::keep(int slot) {
  if (slot < 0 || static_cast<std::size_t>(slot) >= window_robot_.size() || !robot_) return false;
  window_robot_[static_cast<std::size_t>(slot)] = *robot_;  // same sizes: no allocation
  for (int f = 0; f < task_.numFeatures(); ++f)
    window_chif_[static_cast<std::size_t>(f)].col(slot) = loops_.loop(f).chif;
  return true;
}

bool EstimationStage::linearizeKept(int slot, const Eigen::VectorXd& x, LinearizedMeasurements& out) {
  if (slot < 0 || static_cast<std::size_t>(slot) >= window_robot_.size()) return false;
  const std::vector<int>& est = model_.estimated();
  if (chiu_) window_chiu_ = *chiu_;  // the known coordinates
  for (std::size_t k = 0; k < est.size(); ++k) window_chiu_[est[k]] = x[static_cast<Eigen::Index>(k)];
  for (auto& ok : window_ok_) ok = 0;
  for (int j = 0; j < model_.size(); ++j)  // the loops some usable reading reads
    if (out.valid[j]) window_ok_[static_cast<std::size_t>(model_.feature(j))] = 1;
  const RobotData& rd = window_robot_[static_cast<std::size_t>(slot)];
  for (int f = 0; f < task_.numFeatures(); ++f) {
    const std::size_t fi = static_cast<std::size_t>(f);
    if (!window_ok_[fi]) continue;
    LoopData& L = window_loops_[fi];
    L.chif = window_chif_[fi].col(slot);
    const LoopStatus s = model_.close(f, rd, window_chiu_, L);
    const bool ok = !isFailure(s) && s != LoopStatus::NotConverged && closedPhysically(task_.features[fi], s, L.chif);
    if (ok) window_chif_[fi].col(slot) = L.chif;  // the warm start of the next pass
    window_ok_[fi] = ok;
  }
  bool any = false;
  for (int j = 0; j < model_.size(); ++j) {
    if (!window_ok_[static_cast<std::size_t>(model_.feature(j))]) {  // no reading to use, or no model at x
      out.zhat[j] = std::numeric_limits<double>::quiet_NaN();
      out.H.row(j).setConstant(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    out.zhat[j] = model_.predict(j, window_loops_);
    model_.gradient(j, window_loops_, h_row_);
    out.H.row(j) = h_row_.transpose();
    any = true;
  }
  return any;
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
                     !isFailure(loops_.status(m.feature)) &&
                     (!readable_ || readable_[static_cast<std::size_t>(m.feature)]);
  }
  robot_ = &robot;
  q_ = &q;
  chiu_ = &chiu;
  st_ = &st;
  fresh_ = true;
  sigma_points_ = !sigma_loops_.empty() && estimator_->evaluatesAwayFromMean();  // changes at a hand-over
  st.estimator = estimator_->correct(*this, meas_);
  st.estimator.loop_failed = failed_before || isFailure(st.worst_loop);
  takeMean(chiu);
  if (monitor_.enabled()) {  // divergence: restart around the mean with the prior covariance
    bool without_loop = false;
    for (int j = 0; j < model_.size(); ++j) {
      const Measurement& m = task_.measurements[static_cast<std::size_t>(j)];
      const double zj = meas_.z[j];
      without_loop = without_loop || (std::isfinite(zj) && zj >= m.min_range && zj <= m.max_range &&
                                      !closedPhysically(task_.features[static_cast<std::size_t>(m.feature)],
                                                        loops_.status(m.feature), loops_.loop(m.feature).chif));
    }
    // A global search's innovations (a first stage: hypotheses, particles) are not tested; the
    // loops at its estimate are.
    const bool kalman = estimator_->innovationsChiSquared();
    const DivergenceCause c = monitor_.update(kalman ? st.estimator.nis : 0.0, kalman ? st.estimator.used : 0,
                                              kalman && !estimator_->locksOutGating() ? st.estimator.gated : 0,
                                              kalman ? st.estimator.lockout_recoveries : 0, without_loop);
    if (c != DivergenceCause::None) {
      restart_mean_ = estimator_->mean();
      if (estimator_->recover(restart_mean_, prior_covariance_)) {
        takeMean(chiu);
        loops_.jumped();
        if (batch_) batch_->start(restart_mean_, prior_covariance_, chiu);
        st.estimator.divergence = static_cast<int>(c);
      }
    }
  }
  if (batch_ && batch_->active()) {  // the start-up batch: store this cycle, work on the pass
    batch_->record(q, meas_.z, meas_.valid, loops_.loops());
    if (batch_->work() && estimator_->restart(batch_->mean(), batch_->covariance())) {
      takeMean(chiu);
      loops_.jumped();  // a jump of chi_u, not the update's small change
      st.estimator.startup_batch = true;
    }
  }
}

bool EstimationStage::offset(int u, double delta, Eigen::VectorXd& chiu) {
  if (!estimator_) return false;
  const std::vector<int>& est = model_.estimated();
  for (std::size_t k = 0; k < est.size(); ++k) {
    if (est[k] != u) continue;
    restart_mean_ = estimator_->mean();
    restart_mean_[static_cast<Eigen::Index>(k)] += delta;
    restart_covariance_ = estimator_->covariance();
    if (!estimator_->restart(restart_mean_, restart_covariance_)) return false;
    takeMean(chiu);
    return true;
  }
  return false;
}

void EstimationStage::reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance, Eigen::VectorXd& chiu) {
  if (!estimator_) return;
  estimator_->reset(mean, covariance);
  takeMean(chiu);
  if (batch_) batch_->start(mean, covariance, chiu);
}

}  // namespace itasc
