#include "itasc/runtime/startup_batch.hpp"

#include <cmath>

#include <Eigen/Cholesky>

namespace itasc {

StartupBatch::StartupBatch(const Task& task, const MeasurementModel& model, int samples, int per_cycle, double gate)
    : task_(task), model_(model), est_(model.estimated()), samples_(samples), per_cycle_(per_cycle), gate_(gate), rd_(task_.robot) {
  // The last pass starts with `samples` stored and gains one per cycle while it works through
  // per_cycle: it catches up within samples / (per_cycle - 1) cycles.
  capacity_ = samples_ + samples_ / std::max(per_cycle_ - 1, 1) + 2;
  const int n = task_.numJoints(), nz = model_.size();
  const Eigen::Index ne = static_cast<Eigen::Index>(est_.size());
  q_.assign(static_cast<std::size_t>(capacity_), Eigen::VectorXd::Zero(n));
  z_.setZero(nz, capacity_);
  valid_.setZero(nz, capacity_);
  for (int f = 0; f < task_.numFeatures(); ++f) {
    chif_.emplace_back(6, capacity_);
    loops_.emplace_back(task_, f);
  }
  loop_ok_.assign(static_cast<std::size_t>(task_.numFeatures()), 0);
  x0_.setZero(ne);
  x_lin_.setZero(ne);
  g_.setZero(ne);
  dx_.setZero(ne);
  h_.setZero(ne);
  ph_.setZero(ne);
  P0inv_.setZero(ne, ne);
  Lambda_.setZero(ne, ne);
  P_.setZero(ne, ne);
  P_gate_.setZero(ne, ne);
}

void StartupBatch::start(const Eigen::VectorXd& prior_mean, const Eigen::MatrixXd& prior_covariance,
                         const Eigen::VectorXd& chiu) {
  x0_ = prior_mean;
  x_lin_ = prior_mean;
  P_ = prior_covariance;
  P_gate_ = prior_covariance;
  P0inv_.setIdentity();
  llt_.compute(prior_covariance);
  llt_.solveInPlace(P0inv_);
  chiu_lin_ = chiu;
  for (std::size_t k = 0; k < est_.size(); ++k) chiu_lin_[est_[k]] = x_lin_[static_cast<Eigen::Index>(k)];
  count_ = 0;
  passes_ = 0;
  last_pass_ = false;
  active_ = samples_ > 0;
  beginPass();
}

void StartupBatch::record(const Eigen::VectorXd& q, const Eigen::VectorXd& z, const Eigen::VectorXi& valid,
                          const std::vector<LoopData>& loops) {
  if (!active_ || count_ >= capacity_) return;
  q_[static_cast<std::size_t>(count_)] = q;
  z_.col(count_) = z;
  valid_.col(count_) = valid;
  for (std::size_t f = 0; f < loops.size(); ++f) chif_[f].col(count_) = loops[f].chif;
  ++count_;
}

void StartupBatch::beginPass() {
  Lambda_.setZero();
  g_.setZero();
  next_ = 0;
  used_ = 0;
}

void StartupBatch::process(int k) {
  forwardKinematics(task_.robot, q_[static_cast<std::size_t>(k)], rd_);
  for (int f = 0; f < task_.numFeatures(); ++f) {
    LoopData& L = loops_[static_cast<std::size_t>(f)];
    L.chif = chif_[static_cast<std::size_t>(f)].col(k);
    const LoopStatus s = model_.close(f, rd_, chiu_lin_, L);
    const bool ok = !isFailure(s) && s != LoopStatus::NotConverged;
    if (ok) chif_[static_cast<std::size_t>(f)].col(k) = L.chif;  // a better warm start for the next pass
    loop_ok_[static_cast<std::size_t>(f)] = ok;
  }
  const Eigen::Index ne = x_lin_.size();
  for (int j = 0; j < model_.size(); ++j) {
    const Measurement& m = task_.measurements[static_cast<std::size_t>(j)];
    const Eigen::Index jj = j;
    if (!valid_(jj, k) || !loop_ok_[static_cast<std::size_t>(m.feature)]) continue;
    const double w = 1.0 / (m.sigma * m.sigma);
    model_.gradient(j, loops_, h_);
    const double r = z_(jj, k) - model_.predict(j, loops_);
    ph_.noalias() = P_gate_.lazyProduct(h_);
    const double s = h_.dot(ph_) + m.sigma * m.sigma;
    if (!std::isfinite(r) || !(r * r <= gate_ * s)) continue;  // an outlier against the last pass
    for (Eigen::Index c = 0; c < ne; ++c) {
      g_[c] += w * h_[c] * r;
      for (Eigen::Index rr = 0; rr < ne; ++rr) Lambda_(rr, c) += w * h_[rr] * h_[c];
    }
    ++used_;
  }
}

bool StartupBatch::finishPass() {
  ++passes_;
  last_used_ = used_;
  // Lambda += P0^-1, g += P0^-1 (x0 - x_lin); x = x_lin + Lambda^-1 g, P = Lambda^-1.
  Lambda_ += P0inv_;
  dx_ = x0_ - x_lin_;
  g_.noalias() += P0inv_.lazyProduct(dx_);
  llt_.compute(Lambda_);
  if (llt_.info() != Eigen::Success) return false;
  dx_ = g_;
  llt_.solveInPlace(dx_);
  for (Eigen::Index c = 0; c < P_.cols(); ++c) {  // Lambda^-1 column by column (vector solves)
    h_.setZero();
    h_[c] = 1.0;
    llt_.solveInPlace(h_);
    P_.col(c) = h_;
  }
  if (!dx_.allFinite() || !P_.allFinite()) return false;
  for (Eigen::Index c = 0; c < P_.cols(); ++c)  // exactly symmetric
    for (Eigen::Index r = c + 1; r < P_.rows(); ++r) P_(r, c) = P_(c, r) = 0.5 * (P_(r, c) + P_(c, r));
  x_lin_ += dx_;
  P_gate_ = P_;
  for (std::size_t k = 0; k < est_.size(); ++k) chiu_lin_[est_[k]] = x_lin_[static_cast<Eigen::Index>(k)];
  return true;
}

bool StartupBatch::work() {
  if (!active_) return false;
  for (int budget = per_cycle_; budget > 0 && next_ < count_; --budget) process(next_++);
  if (next_ < count_ || count_ == 0) return false;
  const bool ok = finishPass();
  if (last_pass_) active_ = false;
  if (count_ >= samples_) last_pass_ = true;
  beginPass();
  return ok;
}

}  // namespace itasc
