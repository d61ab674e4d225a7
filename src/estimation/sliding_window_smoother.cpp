#include "itasc/estimation/sliding_window_smoother.hpp"

#include <cmath>
#include <stdexcept>

#include "itasc/estimation/gaussian_prior.hpp"
#include "itasc/solver/cholesky.hpp"

namespace itasc {

SlidingWindowSmoother::SlidingWindowSmoother(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                                             const Eigen::VectorXd& fading_factor,
                                             const Eigen::VectorXd& process_noise, int max_measurements,
                                             const EstimatorOptions& options)
    : opt_(options) {
  const Eigen::Index n = mean.size();
  checkGaussianPrior("SlidingWindowSmoother", mean, covariance, fading_factor, process_noise, opt_);
  if (opt_.window < 1) throw std::invalid_argument("window must be at least 1 cycle");
  if (opt_.iterations < 1) throw std::invalid_argument("iterations must be at least 1");
  if (max_measurements < 0) throw std::invalid_argument("max_measurements must not be negative");
  window_ = opt_.window;
  const int m = max_measurements;
  fading_ = fading_factor;
  q_ = process_noise.cwiseAbs2();
  lambda_ = Eigen::VectorXd::Ones(n);
  pending_disp_.setZero(n);
  dx_.setZero(n);
  k_.setZero(n);
  h_.setZero(n);
  ph_.setZero(n);
  tmp_v_.setZero(n);
  x_before_.setZero(n);
  x0_.setZero(n);
  P0_.setZero(n, n);
  tmp_m_.setZero(n, n);
  unseen_.setZero(n, n);
  lin_.resize(m, static_cast<int>(n));
  const std::size_t W = static_cast<std::size_t>(window_);
  xlin_.assign(W, Eigen::VectorXd::Zero(n));
  xf_.assign(W, Eigen::VectorXd::Zero(n));
  disp_.assign(W, Eigen::VectorXd::Zero(n));
  Pf_.assign(W, Eigen::MatrixXd::Zero(n, n));
  dt_.assign(W, 0.0);
  z_.setZero(m, window_);
  valid_.setZero(m, window_);
  reset(mean, covariance);
}

void SlidingWindowSmoother::reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  x_.resize(mean.size());
  P_.resize(covariance.rows(), covariance.cols());
  if (!restart(mean, covariance))
    throw std::invalid_argument("SlidingWindowSmoother: the initial mean must be finite and the covariance positive definite");
}

bool SlidingWindowSmoother::symmetricPositiveDefinite(Eigen::MatrixXd& P) {
  for (Eigen::Index c = 0; c < P.cols(); ++c)
    for (Eigen::Index r = c + 1; r < P.rows(); ++r) P(r, c) = P(c, r) = 0.5 * (P(r, c) + P(c, r));
  tmp_m_ = P;
  return P.allFinite() && choleskyInPlace(tmp_m_);
}

bool SlidingWindowSmoother::restart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  if (mean.size() != x_.size() || covariance.rows() != P_.rows() || covariance.cols() != P_.cols()) return false;
  if (!mean.allFinite() || !covariance.allFinite()) return false;
  Eigen::MatrixXd& work = Pf_[0];  // scratch until the first slot: the window is emptied below
  work = covariance;
  if (!symmetricPositiveDefinite(work)) return false;
  x_ = mean;
  P_ = work;
  x0_ = mean;
  P0_ = work;
  count_ = 0;
  head_ = 0;
  pending_dt_ = 0.0;
  pending_disp_.setZero();
  pass_used_ = 0;
  return true;
}

void SlidingWindowSmoother::propagate(double dt, const Eigen::VectorXd& d, Eigen::VectorXd& x, Eigen::MatrixXd& P) {
  if (!(dt > 0) || !std::isfinite(dt)) return;
  if (!(std::abs(dt - last_dt_) <= 1e-12 * dt)) {  // cached for a fixed cycle time, as the EKF
    for (Eigen::Index i = 0; i < x.size(); ++i) lambda_[i] = std::sqrt(std::pow(fading_[i], dt / opt_.fading_period));
    last_dt_ = dt;
  }
  x += d;
  for (Eigen::Index c = 0; c < P.cols(); ++c)
    for (Eigen::Index r = 0; r < P.rows(); ++r) P(r, c) *= lambda_[r] * lambda_[c];
  P.diagonal() += dt * q_;
}

void SlidingWindowSmoother::predict(double dt, const Eigen::VectorXd& velocity) {
  if (!(dt > 0) || !std::isfinite(dt)) return;
  tmp_v_ = dt * velocity;
  propagate(dt, tmp_v_, x_, P_);
  if (count_ == 0) {  // no slot yet: the arrival cost is at the current time
    x0_ = x_;
    P0_ = P_;
    return;
  }
  pending_dt_ += dt;
  pending_disp_ += tmp_v_;
}

bool SlidingWindowSmoother::update(const LinearizedMeasurements& lin, const Eigen::VectorXd& xl, int slot,
                                   Eigen::VectorXd& x, Eigen::MatrixXd& P, EstimatorReport& rep) {
  const auto z = z_.col(slot);
  const auto valid = valid_.col(slot);
  const Eigen::Index n = x.size();
  dx_ = x - xl;  // the prediction at x: h(xl) + H (x - xl)
  int used = 0;
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    if (!valid[i] || !std::isfinite(z[i]) || !std::isfinite(lin.zhat[i]) || !lin.H.row(i).allFinite()) {
      ++rep.skipped;  // no reading, or no model of it at xl (its loop has no physical solution there)
      continue;
    }
    h_ = lin.H.row(i).transpose();
    const double r = lin.sigma[i] * lin.sigma[i];
    ph_.noalias() = P * h_;
    const double s = h_.dot(ph_) + r;
    const double nu = z[i] - lin.zhat[i] - h_.dot(dx_);
    if (!(s > 0) || !std::isfinite(s) || !std::isfinite(nu)) {
      ++rep.skipped;
      continue;
    }
    const double d2 = nu * nu / s;
    if (!(d2 <= opt_.gate)) {  // the EKF's gate: nu^2 / S against the predicted covariance
      ++rep.gated;
      continue;
    }
    k_ = ph_ / s;
    x.noalias() += k_ * nu;
    dx_.noalias() += k_ * nu;
    // Joseph form for a scalar reading, lower triangle mirrored (as the EKF).
    for (Eigen::Index c = 0; c < n; ++c)
      for (Eigen::Index rr = c; rr < n; ++rr) P(c, rr) = P(rr, c) += -k_[rr] * ph_[c] - ph_[rr] * k_[c] + s * k_[rr] * k_[c];
    rep.nis += d2;
    ++used;
  }
  rep.used += used;
  if (used == 0) return true;
  for (Eigen::Index i = 0; i < n; ++i) P(i, i) = std::max(P(i, i), opt_.min_variance);
  return x.allFinite() && symmetricPositiveDefinite(P);
}

bool SlidingWindowSmoother::linearizeSlot(MeasurementFunction& h, int s, const Eigen::VectorXd& x) {
  lin_.valid = valid_.col(s);  // the function may skip the loops no usable reading reads
  if (history_) return h.linearizeKept(s, x, lin_);
  return h.linearize(x, false, lin_);
}

void SlidingWindowSmoother::foldOldest(MeasurementFunction& h) {
  const int s = head_;
  if (linearizeSlot(h, s, xlin_[static_cast<std::size_t>(s)])) {
    // The arrival-cost update: the oldest readings linearised at their current estimate.
    Eigen::VectorXd& x = xf_[static_cast<std::size_t>(s)];  // the slot's storage as scratch
    Eigen::MatrixXd& P = Pf_[static_cast<std::size_t>(s)];
    x = x0_;
    P = P0_;
    EstimatorReport ignored;
    if (update(lin_, xlin_[static_cast<std::size_t>(s)], s, x, P, ignored)) {
      x0_ = x;
      P0_ = P;
    }
  }
  head_ = (head_ + 1) % window_;
  --count_;
  if (count_ > 0) {  // to the new oldest slot's time
    const std::size_t o = static_cast<std::size_t>(head_);
    propagate(dt_[o], disp_[o], x0_, P0_);
  } else {
    propagate(pending_dt_, pending_disp_, x0_, P0_);
    pending_dt_ = 0.0;
    pending_disp_.setZero();
  }
}

bool SlidingWindowSmoother::pass(MeasurementFunction& h, EstimatorReport& newest) {
  pass_used_ = 0;
  newest = EstimatorReport{};
  EstimatorReport older;
  for (int j = 0; j < count_; ++j) {
    const std::size_t s = static_cast<std::size_t>(ring(j));
    if (j == 0) {
      xf_[s] = x0_;
      Pf_[s] = P0_;
    } else {
      const std::size_t p = static_cast<std::size_t>(ring(j - 1));
      xf_[s] = xf_[p];
      Pf_[s] = Pf_[p];
      propagate(dt_[s], disp_[s], xf_[s], Pf_[s]);
    }
    EstimatorReport& rep = j == count_ - 1 ? newest : older;
    const int si = static_cast<int>(s);
    if (!linearizeSlot(h, si, xlin_[s])) {  // no reading of this slot has a model there
      rep.skipped += static_cast<int>(valid_.rows());
      continue;
    }
    const int before = rep.used;
    if (!update(lin_, xlin_[s], si, xf_[s], Pf_[s], rep)) return false;
    pass_used_ += rep.used - before;
  }
  // Backward (Rauch-Tung-Striebel): the new linearisation trajectory.
  const bool noise = (q_.array() > 0).any();
  xlin_[static_cast<std::size_t>(ring(count_ - 1))] = xf_[static_cast<std::size_t>(ring(count_ - 1))];
  for (int j = count_ - 2; j >= 0; --j) {
    const std::size_t s = static_cast<std::size_t>(ring(j)), sn = static_cast<std::size_t>(ring(j + 1));
    tmp_v_ = xlin_[sn] - xf_[s] - disp_[sn];
    if (noise) {  // C r = Pf (Pf + Q dt)^-1 r
      tmp_m_ = Pf_[s];
      tmp_m_.diagonal() += dt_[sn] * q_;
      if (!choleskyInPlace(tmp_m_)) return false;
      tmp_m_.triangularView<Eigen::Lower>().solveInPlace(tmp_v_);
      tmp_m_.triangularView<Eigen::Lower>().transpose().solveInPlace(tmp_v_);
      k_.noalias() = Pf_[s] * tmp_v_;
      tmp_v_ = k_;
    }
    xlin_[s] = xf_[s] + tmp_v_;
  }
  return true;
}

EstimatorReport SlidingWindowSmoother::correct(MeasurementFunction& h, LinearizedMeasurements& m) {
  EstimatorReport rep;
  if (m.z.size() != z_.rows() || m.valid.size() != z_.rows() || m.sigma.size() != z_.rows()) {
    rep.skipped = static_cast<int>(m.z.size());  // not the readings it was configured for
    return rep;
  }
  lin_.sigma = m.sigma;
  if (history_ && count_ == window_) foldOldest(h);
  // The newest slot: this cycle's readings, its step from the last slot, the predicted mean.
  const std::size_t s = static_cast<std::size_t>(ring(count_));
  const int si = static_cast<int>(s);
  z_.col(si) = m.z;
  valid_.col(si) = m.valid;
  dt_[s] = count_ == 0 ? 0.0 : pending_dt_;
  if (count_ == 0) disp_[s].setZero();
  else disp_[s] = pending_disp_;
  xlin_[s] = x_;
  pending_dt_ = 0.0;
  pending_disp_.setZero();
  ++count_;
  history_ = h.keep(si);
  if (!history_) {  // no history: a window of one slot, the last estimate (predicted) its prior
    x0_ = x_;
    P0_ = P_;
    head_ = si;
    count_ = 1;
    dt_[s] = 0.0;
    disp_[s].setZero();
  }
  bool any = false;
  const std::size_t newest = static_cast<std::size_t>(ring(count_ - 1));
  for (int it = 0; it < opt_.iterations; ++it) {
    x_before_ = x_;
    EstimatorReport r;
    if (!pass(h, r)) {  // a covariance failed: the last good trajectory and estimate stay
      rep.update_rejected = true;
      break;
    }
    rep = r;
    any = true;
    x_ = xf_[newest];
    P_ = Pf_[newest];
    if ((x_ - x_before_).cwiseAbs().maxCoeff() < 1e-12 * (1.0 + x_.cwiseAbs().maxCoeff())) break;
  }
  if (!any) rep.used = 0;
  if (any && lin_.zhat.size() == m.zhat.size() && lin_.H.rows() == m.H.rows() && lin_.H.cols() == m.H.cols()) {
    m.zhat = lin_.zhat;  // the newest slot's linearisation (the last one of the forward pass)
    m.H = lin_.H;
  }
  m.has_hessian = false;
  m.relinearized = false;
  return rep;
}

}  // namespace itasc
