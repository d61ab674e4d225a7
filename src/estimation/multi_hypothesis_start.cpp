#include "itasc/estimation/multi_hypothesis_start.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "itasc/solver/cholesky.hpp"

namespace itasc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
}

MultiHypothesisStart::MultiHypothesisStart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                                           const Eigen::VectorXd& fading_factor, const Eigen::VectorXd& process_noise,
                                           int max_measurements, const EstimatorOptions& options)
    : opt_(options), rng_(options.seed) {
  const Eigen::Index n = mean.size();
  if (n < 1 || n > 64) throw std::invalid_argument("MultiHypothesisStart: from 1 to 64 estimated coordinates");
  if (covariance.rows() != n || covariance.cols() != n)
    throw std::invalid_argument("MultiHypothesisStart: sizes of mean and covariance differ");
  if (opt_.hypotheses < 2 || opt_.hypotheses > 256)
    throw std::invalid_argument("hypotheses must be from 2 to 256, got " + std::to_string(opt_.hypotheses));
  if (opt_.hypothesis_spread == 0.0) {
    const double nd = static_cast<double>(n);
    spread_ = std::min(0.9, std::pow(4.0 / (nd + 2.0), 1.0 / (nd + 4.0)) *
                                std::pow(static_cast<double>(opt_.hypotheses), -1.0 / (nd + 4.0)));
  } else if (opt_.hypothesis_spread > 0 && opt_.hypothesis_spread < 1) {
    spread_ = opt_.hypothesis_spread;
  } else {
    throw std::invalid_argument("hypothesis_spread must be in (0, 1) (0: the default)");
  }
  const std::size_t M = static_cast<std::size_t>(opt_.hypotheses);
  for (std::size_t i = 0; i < M; ++i)  // each checks the options and sizes (throws)
    members_.push_back(std::make_unique<UnscentedKalmanFilter>(mean, covariance, fading_factor, process_noise,
                                                               max_measurements, opt_));
  reports_.assign(M, EstimatorReport{});
  const Eigen::Index m = std::max(max_measurements, 0);
  logw_.setZero(static_cast<Eigen::Index>(M));
  x_.setZero(n);
  e_.setZero(n);
  zhat0_.setZero(m);
  L_.setZero(n, n);
  P_.setZero(n, n);
  H0_.setZero(m, n);
  unseen_.setZero(n, n);
  reset(mean, covariance);
}

int MultiHypothesisStart::alive() const {
  int a = 0;
  for (Eigen::Index i = 0; i < logw_.size(); ++i) a += logw_[i] > kNegInf;
  return a;
}

void MultiHypothesisStart::reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  rng_.reseed(opt_.seed);
  if (!draw(mean, covariance))
    throw std::invalid_argument("MultiHypothesisStart: the mean must be finite and the covariance positive definite");
}

bool MultiHypothesisStart::restart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  return draw(mean, covariance);
}

bool MultiHypothesisStart::draw(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  const Eigen::Index n = L_.rows();
  if (mean.size() != n || covariance.rows() != n || covariance.cols() != n) return false;
  if (!mean.allFinite() || !covariance.allFinite()) return false;
  for (Eigen::Index c = 0; c < n; ++c)
    for (Eigen::Index r = c; r < n; ++r) L_(r, c) = 0.5 * (covariance(r, c) + covariance(c, r));
  if (!choleskyInPlace(L_)) return false;
  P_ = (spread_ * spread_) * covariance;
  const double f = std::sqrt(1.0 - spread_ * spread_);
  for (std::size_t i = 0; i < members_.size(); ++i) {
    x_ = mean;
    if (i > 0) {
      for (Eigen::Index r = 0; r < n; ++r) e_[r] = rng_.normal();
      for (Eigen::Index r = 0; r < n; ++r)
        for (Eigen::Index c = 0; c <= r; ++c) x_[r] += f * L_(r, c) * e_[c];
    }
    if (!members_[i]->restart(x_, P_)) return false;
  }
  logw_.setZero();
  best_ = 0;
  return true;
}

void MultiHypothesisStart::predict(double dt, const Eigen::VectorXd& velocity) {
  for (std::size_t i = 0; i < members_.size(); ++i)
    if (logw_[static_cast<Eigen::Index>(i)] > kNegInf) members_[i]->predict(dt, velocity);
}

EstimatorReport MultiHypothesisStart::correct(MeasurementFunction& h, LinearizedMeasurements& m) {
  const Eigen::Index mz = m.z.size();
  EstimatorReport rep;
  int valid = 0;
  for (Eigen::Index j = 0; j < mz; ++j) valid += m.valid[j] != 0;
  if (mz > zhat0_.size() || !h.linearize(members_[best_]->mean(), false, m)) {  // at the mean reported
    rep.skipped = valid;
    rep.hypotheses = alive();
    return rep;
  }
  zhat0_.head(mz) = m.zhat;
  H0_.topRows(mz) = m.H;
  for (std::size_t i = 0; i < members_.size(); ++i) {
    const Eigen::Index ii = static_cast<Eigen::Index>(i);
    if (!(logw_[ii] > kNegInf)) continue;
    UnscentedKalmanFilter& u = *members_[i];
    const EstimatorReport r = u.correct(h, m);
    reports_[i] = r;
    bool dead = false;  // a reading to use without a value at this hypothesis' mean
    for (Eigen::Index j = 0; j < mz; ++j)
      if (m.valid[j] && std::isfinite(m.z[j]) && !std::isfinite(m.zhat[j])) dead = true;
    if (dead) {
      logw_[ii] = kNegInf;
      continue;
    }
    if (r.sigma_points_failed || r.used + r.gated == 0) continue;
    const Eigen::VectorXd& zb = u.predictedReadings();
    const Eigen::MatrixXd& S = u.innovationCovariance();
    for (Eigen::Index j = 0; j < mz; ++j) {
      if (!m.valid[j] || !std::isfinite(m.z[j]) || !(S(j, j) > 0)) continue;
      const double nu = m.z[j] - zb[j];
      logw_[ii] -= 0.5 * (nu * nu / S(j, j) + std::log(S(j, j)));
    }
  }
  // The best, the weights relative to it, the hopeless dropped (never all: the best stays).
  double lmax = kNegInf;
  std::size_t best = best_;
  for (std::size_t i = 0; i < members_.size(); ++i)
    if (logw_[static_cast<Eigen::Index>(i)] > lmax) {
      lmax = logw_[static_cast<Eigen::Index>(i)];
      best = i;
    }
  if (lmax > kNegInf) {
    best_ = best;
    for (Eigen::Index i = 0; i < logw_.size(); ++i) {
      logw_[i] -= lmax;
      if (logw_[i] < -30.0) logw_[i] = kNegInf;
    }
  } else {  // every hypothesis lost its model: keep the last best (its weight back to 0)
    logw_[static_cast<Eigen::Index>(best_)] = 0.0;
  }
  rep = reports_[best_];
  rep.hypotheses = alive();
  m.zhat = zhat0_.head(mz);
  m.H = H0_.topRows(mz);
  return rep;
}

}  // namespace itasc
