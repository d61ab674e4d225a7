#include "itasc/estimation/particle_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "itasc/solver/cholesky.hpp"

namespace itasc {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
// The moves' prior N(m0, w^2 P0): exact (w = 1) at the first update from a drawn Gaussian;
// afterwards the cloud's Gaussian only approximates the last posterior, which on a curved
// posterior (a sheet, an arc) it cuts short at the ends, a little more every cycle: widened by
// w = 2 there, so that the likelihood, not the Gaussian, shapes the cloud.
constexpr double kMovePriorWidening = 2.0;
}

ParticleFilter::ParticleFilter(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                               const Eigen::VectorXd& fading_factor, const Eigen::VectorXd& process_noise,
                               int max_measurements, const EstimatorOptions& options)
    : opt_(options), rng_(options.seed) {
  const Eigen::Index n = mean.size();
  if (n < 1 || n > 64) throw std::invalid_argument("ParticleFilter: from 1 to 64 estimated coordinates");
  if (covariance.rows() != n || covariance.cols() != n || fading_factor.size() != n || process_noise.size() != n)
    throw std::invalid_argument("ParticleFilter: sizes of mean, covariance, fading and noise differ");
  if (!(fading_factor.array() >= 1.0).all()) throw std::invalid_argument("fading factors must be >= 1");
  if (!(opt_.fading_period > 0)) throw std::invalid_argument("fading_period must be positive");
  if (!(opt_.gate > 0)) throw std::invalid_argument("gate must be positive");
  if (opt_.lockout < 1) throw std::invalid_argument("lockout must be at least 1");
  if (opt_.particles < 1 || opt_.particles > 1000000)
    throw std::invalid_argument("particles must be from 1 to 1000000, got " + std::to_string(opt_.particles));
  if (!(opt_.resample_ess > 0 && opt_.resample_ess <= 1)) throw std::invalid_argument("resample_ess must be in (0, 1]");
  if (!(opt_.tempering_ess > 0 && opt_.tempering_ess <= 1)) throw std::invalid_argument("tempering_ess must be in (0, 1]");
  if (opt_.tempering_stages < 1 || opt_.tempering_stages > 100)
    throw std::invalid_argument("tempering_stages must be from 1 to 100");
  if (!(opt_.liu_west_discount > 1.0 / 3.0 && opt_.liu_west_discount < 1))
    throw std::invalid_argument("liu_west_discount must be in (1/3, 1)");
  const double d = opt_.liu_west_discount;
  a_ = (3 * d - 1) / (2 * d);
  hk_ = std::sqrt(1 - a_ * a_);
  const Eigen::Index N = opt_.particles, m = std::max(max_measurements, 0);
  consecutive_gated_.assign(static_cast<std::size_t>(m), 0);
  fading_ = fading_factor;
  fades_ = (fading_factor.array() > 1.0).any();
  q_ = process_noise.cwiseAbs2();
  lambda_ = Eigen::VectorXd::Ones(n);
  X_.setZero(n, N);
  Xnew_.setZero(n, N);
  Y_.setZero(m, N);
  P_.setZero(n, n);
  V_.setZero(n, n);
  L_.setZero(n, n);
  H0_.setZero(m, n);
  unseen_.setZero(n, n);
  w_.setZero(N);
  sqrt_w_.setZero(N);
  logw_.setZero(N);
  ll_.setZero(N);
  llnew_.setZero(N);
  mean_.setZero(n);
  m0_.setZero(n);
  r_.setZero(n);
  L0_.setZero(n, n);
  zhat0_.setZero(m);
  tmp_.setZero(n);
  e_.setZero(n);
  xo_.setZero(n);
  use_.setZero(m);
  idx_.setZero(N);
  reset(mean, covariance);
}

void ParticleFilter::reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  rng_.reseed(opt_.seed);
  if (!draw(mean, covariance))
    throw std::invalid_argument("ParticleFilter: the mean must be finite and the covariance positive definite, of size " +
                                std::to_string(L_.rows()));
  for (auto& c : consecutive_gated_) c = 0;
}

bool ParticleFilter::restart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) { return draw(mean, covariance); }

bool ParticleFilter::draw(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  const Eigen::Index n = L_.rows(), N = X_.cols();
  if (mean.size() != n || covariance.rows() != n || covariance.cols() != n) return false;
  if (!mean.allFinite() || !covariance.allFinite()) return false;
  for (Eigen::Index c = 0; c < n; ++c)
    for (Eigen::Index r = c; r < n; ++r) L_(r, c) = 0.5 * (covariance(r, c) + covariance(c, r));
  if (!choleskyInPlace(L_)) return false;
  for (Eigen::Index i = 0; i < N; ++i) {
    for (Eigen::Index r = 0; r < n; ++r) e_[r] = rng_.normal();
    for (Eigen::Index r = 0; r < n; ++r) {
      double s = mean[r];
      for (Eigen::Index c = 0; c <= r; ++c) s += L_(r, c) * e_[c];
      X_(r, i) = s;
    }
  }
  logw_.setZero();
  w_.setConstant(1.0 / static_cast<double>(N));
  ess_ = static_cast<double>(N);
  from_prior_ = true;
  computeMoments();
  return true;
}

void ParticleFilter::weightedMoments() {
  // mean = X w; V = D D^T with D = (X - mean 1^T) diag(sqrt w), in Xnew_ (scratch until the
  // next resampling): Eigen's matrix-vector and symmetric rank-k products, not loops over the
  // particles (up to three times a cycle over N x n values). X is finite (drawn, moved
  // and propagated from finite values), so particles of weight 0 add exact zeros.
  mean_.noalias() = X_ * w_;
  sqrt_w_ = w_.cwiseSqrt();
  Xnew_ = (X_.colwise() - mean_) * sqrt_w_.asDiagonal();
  V_.setZero();
  V_.selfadjointView<Eigen::Lower>().rankUpdate(Xnew_);
  V_.triangularView<Eigen::StrictlyUpper>() = V_.transpose();
}

void ParticleFilter::computeMoments() {
  weightedMoments();
  P_ = V_;
  for (Eigen::Index i = 0; i < P_.rows(); ++i) P_(i, i) = std::max(P_(i, i), opt_.min_variance);
}

void ParticleFilter::normaliseWeights() {
  const Eigen::Index N = w_.size();
  double lmax = kNegInf;
  for (Eigen::Index i = 0; i < N; ++i) lmax = std::max(lmax, logw_[i]);
  double sum = 0.0;
  for (Eigen::Index i = 0; i < N; ++i) {
    logw_[i] -= lmax;
    w_[i] = std::exp(logw_[i]);  // exp(-inf) = 0
    sum += w_[i];
  }
  double s2 = 0.0;
  for (Eigen::Index i = 0; i < N; ++i) {
    w_[i] /= sum;
    s2 += w_[i] * w_[i];
  }
  ess_ = 1.0 / s2;
}

void ParticleFilter::predict(double dt, const Eigen::VectorXd& velocity) {
  if (!(dt > 0) || !std::isfinite(dt)) return;
  const Eigen::Index n = X_.rows(), N = X_.cols();
  if (!(std::abs(dt - last_dt_) <= 1e-12 * dt)) {
    for (Eigen::Index i = 0; i < n; ++i) lambda_[i] = std::sqrt(std::pow(fading_[i], dt / opt_.fading_period));
    last_dt_ = dt;
  }
  for (Eigen::Index i = 0; i < N; ++i)
    for (Eigen::Index r = 0; r < n; ++r) {
      double x = X_(r, i);
      if (fades_) x = mean_[r] + lambda_[r] * (x - mean_[r]);
      X_(r, i) = x + dt * velocity[r];
    }
  bool noise = false;
  for (Eigen::Index r = 0; r < n; ++r) {
    if (!(q_[r] > 0)) continue;
    noise = true;
    const double s = std::sqrt(q_[r] * dt);
    for (Eigen::Index i = 0; i < N; ++i) X_(r, i) += s * rng_.normal();
  }
  if (noise) {
    computeMoments();
    return;
  }
  // Without process noise the moments follow in closed form (to rounding; the weights sum to
  // 1): x' = m + Lambda (x - m) + v dt gives m' = m + v dt and V' = Lambda V Lambda.
  mean_ += dt * velocity;
  if (fades_) V_ = lambda_.asDiagonal() * V_ * lambda_.asDiagonal();
  P_ = V_;
  for (Eigen::Index i = 0; i < P_.rows(); ++i) P_(i, i) = std::max(P_(i, i), opt_.min_variance);
}

int ParticleFilter::evaluateParticles(MeasurementFunction& h, LinearizedMeasurements& m, bool store) {
  // store: predictions of every candidate (use_ != 0) into Y_ (NaN: no value), ll_ left for
  // later; else ll_ over the readings in use (use_ == 1).
  const Eigen::Index N = X_.cols(), mz = m.z.size();
  int alive = 0;
  for (Eigen::Index i = 0; i < N; ++i) {
    if (w_[i] == 0.0 && !store) {
      ll_[i] = kNegInf;
      continue;
    }
    tmp_ = X_.col(i);
    const bool ok = h.evaluate(tmp_, m);
    if (store) {
      for (Eigen::Index j = 0; j < mz; ++j)
        if (use_[j]) Y_(j, i) = ok ? m.zhat[j] : std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    double l = 0.0;
    if (!ok) {
      l = kNegInf;
    } else {
      for (Eigen::Index j = 0; j < mz; ++j) {
        if (use_[j] != 1) continue;
        const double zh = m.zhat[j];
        if (!std::isfinite(zh)) {
          l = kNegInf;
          break;
        }
        const double d = (m.z[j] - zh) / m.sigma[j];
        l -= 0.5 * d * d;
      }
    }
    ll_[i] = l;
    alive += l > kNegInf;
  }
  return alive;
}

double ParticleFilter::conditionalEss(double phi, double lmax) const {
  const Eigen::Index N = w_.size();
  double s1 = 0.0, s2 = 0.0;
  for (Eigen::Index i = 0; i < N; ++i) {
    if (!(ll_[i] > kNegInf) || w_[i] == 0.0) continue;
    const double u = std::exp(phi * (ll_[i] - lmax));
    s1 += w_[i] * u;
    s2 += w_[i] * u * u;
  }
  return s2 > 0 ? static_cast<double>(N) * s1 * s1 / s2 : 0.0;
}

double ParticleFilter::logPrior0(const Eigen::VectorXd& x) {
  const Eigen::Index n = x.size();
  double q = 0.0;
  for (Eigen::Index r = 0; r < n; ++r) {  // r_ = L0^-1 (x - m0)
    double v = x[r] - m0_[r];
    for (Eigen::Index c = 0; c < r; ++c) v -= L0_(r, c) * r_[c];
    r_[r] = v / L0_(r, r);
    q += r_[r] * r_[r];
  }
  return -0.5 * q;
}

double ParticleFilter::logLikelihood(MeasurementFunction& h, LinearizedMeasurements& m, const Eigen::VectorXd& x) {
  if (!h.evaluate(x, m)) return kNegInf;
  double l = 0.0;
  for (Eigen::Index j = 0; j < m.z.size(); ++j) {
    if (use_[j] != 1) continue;
    const double zh = m.zhat[j];
    if (!std::isfinite(zh)) return kNegInf;  // the loop does not close there: likelihood 0
    const double d = (m.z[j] - zh) / m.sigma[j];
    l -= 0.5 * d * d;
  }
  return l;
}

void ParticleFilter::resampleAndMove(MeasurementFunction& h, LinearizedMeasurements& m, double phi) {
  const Eigen::Index n = X_.rows(), N = X_.cols();
  weightedMoments();  // mean_, V_ of the weighted cloud: the kernel's centre and covariance
  L_ = V_;
  if (!choleskyInPlace(L_)) {  // a degenerate cloud: the diagonal only
    L_.setZero();
    for (Eigen::Index r = 0; r < n; ++r) L_(r, r) = std::sqrt(std::max(V_(r, r), opt_.min_variance));
  }
  // Systematic resampling (each particle keeps its log-likelihood).
  const double step = 1.0 / static_cast<double>(N);
  double t = rng_.uniform() * step, c = w_[0];
  Eigen::Index j = 0;
  for (Eigen::Index k = 0; k < N; ++k, t += step) {
    while (t > c && j < N - 1) c += w_[++j];
    Xnew_.col(k) = X_.col(j);
    llnew_[k] = ll_[j];
  }
  X_.swap(Xnew_);
  ll_.swap(llnew_);
  logw_.setZero();
  w_.setConstant(step);
  ess_ = static_cast<double>(N);
  // Move: proposal x' = a x + (1 - a) xbar + h L e (Liu-West), accepted with the
  // Metropolis-Hastings ratio of the target N(m0, P0) p(z | x)^phi and of the proposal.
  const double inv_h2 = 1.0 / (hk_ * hk_);
  for (Eigen::Index k = 0; k < N; ++k) {
    for (Eigen::Index r = 0; r < n; ++r) e_[r] = rng_.normal();
    double log_fwd = 0.0;  // log q(x' | x) = -|e|^2 / 2
    for (Eigen::Index r = 0; r < n; ++r) {
      log_fwd -= 0.5 * e_[r] * e_[r];
      double s = 0.0;
      for (Eigen::Index cc = 0; cc <= r; ++cc) s += L_(r, cc) * e_[cc];
      tmp_[r] = a_ * X_(r, k) + (1 - a_) * mean_[r] + hk_ * s;
    }
    if (!(phi > 0)) {  // no target this cycle: the Liu-West kernel alone
      X_.col(k) = tmp_;
      continue;
    }
    // log q(x | x') = -|L^-1 (x - a x' - (1 - a) xbar)|^2 / (2 h^2)
    double log_bwd = 0.0;
    for (Eigen::Index r = 0; r < n; ++r) {
      double v = X_(r, k) - a_ * tmp_[r] - (1 - a_) * mean_[r];
      for (Eigen::Index cc = 0; cc < r; ++cc) v -= L_(r, cc) * e_[cc];
      e_[r] = v / L_(r, r);  // e_ reused for L^-1 (...)
      log_bwd -= 0.5 * e_[r] * e_[r] * inv_h2;
    }
    const double lp_new = logPrior0(tmp_);
    xo_ = X_.col(k);
    const double lp_old = logPrior0(xo_);
    const double ll_new = logLikelihood(h, m, tmp_);
    if (!(ll_new > kNegInf)) continue;
    const double log_alpha = lp_new - lp_old + phi * (ll_new - ll_[k]) + log_bwd - log_fwd;
    if (std::log(rng_.uniform()) < log_alpha) {
      X_.col(k) = tmp_;
      ll_[k] = ll_new;
      ++moves_accepted_;
    }
  }
}

EstimatorReport ParticleFilter::correct(MeasurementFunction& h, LinearizedMeasurements& m) {
  EstimatorReport rep;
  const Eigen::Index N = X_.cols(), mz = m.z.size();
  m.has_hessian = false;
  m.relinearized = false;
  int valid = 0;
  for (Eigen::Index j = 0; j < mz; ++j) valid += m.valid[j] != 0;
  rep.ess = ess_;
  if (mz > Y_.rows() || !h.linearize(mean_, false, m)) {  // no model at the mean
    rep.skipped = valid;
    return rep;
  }
  int candidates = 0;
  for (Eigen::Index j = 0; j < mz; ++j) {
    use_[j] = m.valid[j] && std::isfinite(m.z[j]) && std::isfinite(m.zhat[j]) && m.sigma[j] > 0;
    candidates += use_[j];
    rep.skipped += m.valid[j] && !use_[j];
  }
  if (candidates == 0) return rep;
  zhat0_.head(mz) = m.zhat;
  H0_.topRows(mz) = m.H;
  // The cloud before this cycle's readings, as a Gaussian: the moves' prior.
  m0_ = mean_;
  L0_ = P_;
  if (!choleskyInPlace(L0_)) {
    L0_.setZero();
    for (Eigen::Index r = 0; r < L0_.rows(); ++r) L0_(r, r) = std::sqrt(std::max(P_(r, r), opt_.min_variance));
  }
  if (!from_prior_) L0_ *= kMovePriorWidening;  // the cloud's Gaussian only approximates the last posterior
  moves_accepted_ = 0;

  // Stage 0: every particle's predictions, then the gate against the cloud's predictive
  // distribution.
  evaluateParticles(h, m, true);
  double kappa_max = 0.0;
  for (Eigen::Index j = 0; j < mz; ++j) {
    if (!use_[j]) continue;
    double sw = 0.0, mu = 0.0;
    for (Eigen::Index i = 0; i < N; ++i)
      if (std::isfinite(Y_(j, i))) {
        sw += w_[i];
        mu += w_[i] * Y_(j, i);
      }
    if (!(sw > 0)) {  // no particle predicts this reading
      use_[j] = 0;
      ++rep.skipped;
      continue;
    }
    mu /= sw;
    double var = 0.0;
    for (Eigen::Index i = 0; i < N; ++i)
      if (std::isfinite(Y_(j, i))) var += w_[i] * (Y_(j, i) - mu) * (Y_(j, i) - mu);
    var /= sw;
    const double r = m.sigma[j] * m.sigma[j], s = var + r, nu = m.z[j] - mu;
    int& gated_in_a_row = consecutive_gated_[static_cast<std::size_t>(j)];
    if (!(nu * nu / s <= opt_.gate)) {
      ++rep.gated;
      use_[j] = 2;  // predicted, not used
      if (++gated_in_a_row >= opt_.lockout && var > 0) {
        kappa_max = std::max(kappa_max, (nu * nu / opt_.gate - r) / var);
        gated_in_a_row = 0;
        ++rep.lockout_recoveries;
      }
      continue;
    }
    gated_in_a_row = 0;
    rep.nis += nu * nu / s;
    ++rep.used;
  }

  // Tempering stages.
  const double target = opt_.tempering_ess * static_cast<double>(N);
  double remaining = 1.0;
  bool rejected = rep.used == 0;
  for (int stage = 0; stage < opt_.tempering_stages && !rejected; ++stage) {
    int alive = 0;
    if (stage == 0) {
      for (Eigen::Index i = 0; i < N; ++i) {
        double l = w_[i] > 0 ? 0.0 : kNegInf;
        for (Eigen::Index j = 0; j < mz && l > kNegInf; ++j) {
          if (use_[j] != 1) continue;
          const double zh = Y_(j, i);
          if (!std::isfinite(zh)) {
            l = kNegInf;  // the loop does not close at this particle: likelihood 0
            break;
          }
          const double d = (m.z[j] - zh) / m.sigma[j];
          l -= 0.5 * d * d;
        }
        ll_[i] = l;
        alive += l > kNegInf;
      }
    } else {  // ll_ of the moved particles (resampleAndMove)
      for (Eigen::Index i = 0; i < N; ++i) alive += ll_[i] > kNegInf;
    }
    if (alive == 0) {  // no particle with likelihood above 0
      rejected = stage == 0;
      break;
    }
    double lmax = kNegInf;
    for (Eigen::Index i = 0; i < N; ++i) lmax = std::max(lmax, ll_[i]);
    double phi = remaining;
    if (conditionalEss(phi, lmax) < target) {  // bisection on log2 phi in [log2 r - 30, log2 r]
      double lo = -30.0, hi = 0.0;
      for (int it = 0; it < 8; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (conditionalEss(remaining * std::exp2(mid), lmax) >= target) lo = mid;
        else hi = mid;
      }
      phi = remaining * std::exp2(lo);
    }
    for (Eigen::Index i = 0; i < N; ++i) logw_[i] = ll_[i] > kNegInf ? logw_[i] + phi * (ll_[i] - lmax) : kNegInf;
    normaliseWeights();
    remaining -= phi;
    rep.tempering += phi;
    if (remaining <= 1e-12) break;
    if (stage + 1 < opt_.tempering_stages) {
      resampleAndMove(h, m, rep.tempering);
      ++rep.resampled;
    }
  }
  if (rejected) {
    rep.update_rejected = rep.used > 0;
    rep.skipped += rep.used;
    rep.used = 0;
    rep.nis = 0.0;
    rep.tempering = 0.0;
  }
  if (ess_ < opt_.resample_ess * static_cast<double>(N)) {
    resampleAndMove(h, m, rep.tempering);
    ++rep.resampled;
  }
  if (kappa_max > 1.0) {  // lock-out: spread the cloud about its mean
    weightedMoments();
    const double f = std::sqrt(kappa_max);
    for (Eigen::Index i = 0; i < N; ++i)
      for (Eigen::Index r = 0; r < X_.rows(); ++r) X_(r, i) = mean_[r] + f * (X_(r, i) - mean_[r]);
  }
  if (rep.used > 0) from_prior_ = false;
  computeMoments();
  rep.ess = ess_;
  m.zhat = zhat0_.head(mz);  // m holds the linearisation at the prior mean
  m.H = H0_.topRows(mz);
  return rep;
}

}  // namespace itasc
