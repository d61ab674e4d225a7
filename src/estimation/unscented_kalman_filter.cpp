#include "itasc/estimation/unscented_kalman_filter.hpp"

#include <cmath>
#include <stdexcept>

#include "itasc/estimation/gaussian_prior.hpp"
#include "itasc/solver/cholesky.hpp"

namespace itasc {

UnscentedKalmanFilter::UnscentedKalmanFilter(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                                             const Eigen::VectorXd& fading_factor,
                                             const Eigen::VectorXd& process_noise, int max_measurements,
                                             const EstimatorOptions& options)
    : opt_(options) {
  const Eigen::Index n = mean.size();
  if (n < 1 || n > 64) throw std::invalid_argument("UnscentedKalmanFilter: from 1 to 64 estimated coordinates");
  checkGaussianPrior("UnscentedKalmanFilter", mean, covariance, fading_factor, process_noise, opt_);
  if (opt_.lockout < 1) throw std::invalid_argument("lockout must be at least 1");
  if (!(opt_.ukf_alpha > 0 && opt_.ukf_alpha <= 1)) throw std::invalid_argument("ukf_alpha must be in (0, 1]");
  if (!(opt_.ukf_beta >= 0) || !std::isfinite(opt_.ukf_beta)) throw std::invalid_argument("ukf_beta must be >= 0");
  if (!(opt_.ukf_kappa >= 0) || !std::isfinite(opt_.ukf_kappa)) throw std::invalid_argument("ukf_kappa must be >= 0");
  if (opt_.ukf_retries < 0 || opt_.ukf_retries > 20) throw std::invalid_argument("ukf_retries must be from 0 to 20");
  const Eigen::Index m = std::max(max_measurements, 0);
  consecutive_gated_.assign(static_cast<std::size_t>(m), 0);
  fading_ = fading_factor;
  q_ = process_noise.cwiseAbs2();
  lambda_ = Eigen::VectorXd::Ones(n);
  L_.setZero(n, n);
  P_sym_.setZero(n, n);
  P_.setZero(n, n);
  P_prior_.setZero(n, n);
  x_.setZero(n);
  x_prior_.setZero(n);
  X_.setZero(n, 2 * n);  // X_k - x of the points k = 1 .. 2n (the centre's is 0)
  Y_.setZero(m, 2 * n + 1);
  zbar_.setZero(m);
  S_.setZero(m, m);
  C_.setZero(n, m);
  SA_.setZero(m, m);
  work_.setZero(m, n);  // L_S^-1 C_A^T
  zhat0_.setZero(m);
  H0_.setZero(m, n);
  nuA_.setZero(m);
  tmp_.setZero(n);
  used_.setZero(m);
  candidate_.setZero(m);
  no_value_.setZero(m);
  unseen_.setZero(n, n);
  reset(mean, covariance);
}

void UnscentedKalmanFilter::reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  if (!restart(mean, covariance))
    throw std::invalid_argument("UnscentedKalmanFilter: the mean must be finite and the covariance positive definite, of size " +
                                std::to_string(L_.rows()));
}

bool UnscentedKalmanFilter::restart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  const Eigen::Index n = L_.rows();
  if (mean.size() != n || covariance.rows() != n || covariance.cols() != n) return false;
  if (!mean.allFinite() || !covariance.allFinite()) return false;
  for (Eigen::Index c = 0; c < n; ++c)  // the symmetric part, exactly symmetric from here on
    for (Eigen::Index r = c; r < n; ++r) P_sym_(c, r) = P_sym_(r, c) = 0.5 * (covariance(r, c) + covariance(c, r));
  L_ = P_sym_;
  if (!choleskyInPlace(L_)) return false;
  x_ = mean;
  x_prior_ = mean;
  P_ = P_sym_;
  P_prior_ = P_sym_;
  return true;
}

void UnscentedKalmanFilter::predict(double dt, const Eigen::VectorXd& velocity) {
  // The EKF's time update (linear, so the same for any Gaussian filter).
  if (!(dt > 0) || !std::isfinite(dt)) return;
  if (!(std::abs(dt - last_dt_) <= 1e-12 * dt)) {
    for (Eigen::Index i = 0; i < x_.size(); ++i) lambda_[i] = std::sqrt(std::pow(fading_[i], dt / opt_.fading_period));
    last_dt_ = dt;
  }
  x_.noalias() += dt * velocity;
  for (Eigen::Index c = 0; c < P_.cols(); ++c)
    for (Eigen::Index r = 0; r < P_.rows(); ++r) P_(r, c) *= lambda_[r] * lambda_[c];
  P_.diagonal() += dt * q_;
}

bool UnscentedKalmanFilter::evaluateSigmaPoints(MeasurementFunction& h, LinearizedMeasurements& m, double alpha) {
  const Eigen::Index n = x_.size(), mz = m.z.size();
  const double g = std::sqrt(alpha * alpha * (static_cast<double>(n) + opt_.ukf_kappa));
  bool all = true;  // every reading to use has a value at every point
  h_answered_ = true;
  no_value_.setZero();
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int side = 0; side < 2; ++side) {
      const Eigen::Index k = 2 * i + side;  // point k + 1; X_.col(k) = X_{k+1} - x
      const double s = side == 0 ? g : -g;
      for (Eigen::Index r = 0; r < n; ++r) X_(r, k) = r < i ? 0.0 : s * L_(r, i);  // L_ lower triangular
      tmp_ = x_ + X_.col(k);
      if (!h.evaluate(tmp_, m)) {
        h_answered_ = false;
        return false;
      }
      for (Eigen::Index j = 0; j < mz; ++j) {
        if (!candidate_[j]) continue;
        if (!std::isfinite(m.zhat[j])) {
          no_value_[j] = 1;
          all = false;
        }
        Y_(j, k + 1) = m.zhat[j];
      }
    }
  }
  return all;
}

EstimatorReport UnscentedKalmanFilter::correct(MeasurementFunction& h, LinearizedMeasurements& m) {
  EstimatorReport rep;
  const Eigen::Index n = x_.size(), mz = m.z.size();
  m.has_hessian = false;
  m.relinearized = false;
  int valid = 0;
  for (Eigen::Index j = 0; j < mz; ++j) valid += m.valid[j] != 0;
  if (mz > Y_.rows() || !h.linearize(x_, false, m)) {  // no model at the mean: nothing to update with
    rep.skipped = valid;
    return rep;
  }
  // The readings to use: valid, finite, predicted at the mean.
  int candidates = 0;
  for (Eigen::Index j = 0; j < mz; ++j) {
    candidate_[j] = m.valid[j] && std::isfinite(m.z[j]) && std::isfinite(m.zhat[j]);
    candidates += candidate_[j];
    rep.skipped += m.valid[j] && !candidate_[j];
  }
  if (candidates == 0) return rep;
  zhat0_.head(mz) = m.zhat;
  H0_.topRows(mz) = m.H;
  for (Eigen::Index j = 0; j < mz; ++j) Y_(j, 0) = zhat0_[j];
  x_prior_ = x_;
  P_prior_ = P_;
  for (Eigen::Index c = 0; c < n; ++c)
    for (Eigen::Index r = c; r < n; ++r) L_(r, c) = P_(r, c);
  if (!choleskyInPlace(L_)) {  // P lost positive definiteness (cannot happen after a checked update)
    rep.update_rejected = true;
    rep.skipped += candidates;
    return rep;
  }
  double alpha = opt_.ukf_alpha;
  bool ok = evaluateSigmaPoints(h, m, alpha);
  for (int retry = 0; !ok && retry < opt_.ukf_retries; ++retry) {
    alpha *= 0.5;
    ++rep.spread_reductions;
    ok = evaluateSigmaPoints(h, m, alpha);
  }
  m.zhat = zhat0_.head(mz);  // m holds the linearisation at the mean
  m.H = H0_.topRows(mz);
  if (!ok) {  // the last set: leave out the readings without a value at some point, if h had one
    for (Eigen::Index j = 0; j < mz; ++j) {
      if (!candidate_[j] || !no_value_[j]) continue;
      candidate_[j] = 0;
      --candidates;
      ++rep.skipped;
    }
    if (!h_answered_ || candidates == 0) {
      rep.sigma_points_failed = true;
      rep.skipped += candidates;
      return rep;
    }
  }

  // Weights of the scaled unscented transform at this alpha.
  const double c = alpha * alpha * (static_cast<double>(n) + opt_.ukf_kappa);
  const double w0c = 1.0 - static_cast<double>(n) / c + 1.0 - alpha * alpha + opt_.ukf_beta;
  const double wi = 0.5 / c;
  const Eigen::Index np = 2 * n;
  // zbar = Y_0 + sum_k W_k (Y_k - Y_0) (the weights sum to 1), S, C over the candidate rows.
  zbar_.setZero();
  S_.setZero();
  C_.setZero();
  for (Eigen::Index j = 0; j < mz; ++j) {
    if (!candidate_[j]) continue;
    double d = 0.0;
    for (Eigen::Index k = 1; k <= np; ++k) d += Y_(j, k) - Y_(j, 0);
    zbar_[j] = Y_(j, 0) + wi * d;
  }
  for (Eigen::Index a = 0; a < mz; ++a) {
    if (!candidate_[a]) continue;
    for (Eigen::Index b = a; b < mz; ++b) {
      if (!candidate_[b]) continue;
      double s = w0c * (Y_(a, 0) - zbar_[a]) * (Y_(b, 0) - zbar_[b]);
      for (Eigen::Index k = 1; k <= np; ++k) s += wi * (Y_(a, k) - zbar_[a]) * (Y_(b, k) - zbar_[b]);
      S_(a, b) = S_(b, a) = s;
    }
    S_(a, a) += m.sigma[a] * m.sigma[a];
    for (Eigen::Index i = 0; i < n; ++i) {
      double s = 0.0;
      for (Eigen::Index k = 1; k <= np; ++k) s += X_(i, k - 1) * (Y_(a, k) - zbar_[a]);
      C_(i, a) = wi * s;
    }
  }

  // Gate each reading alone (with the EKF's lock-out recovery), then one joint update.
  Eigen::Index na = 0;
  for (Eigen::Index j = 0; j < mz; ++j) {
    if (!candidate_[j]) continue;
    const double r = m.sigma[j] * m.sigma[j];
    const double nu = m.z[j] - zbar_[j];
    double s = S_(j, j);
    if (!(s > 0) || !std::isfinite(s) || !std::isfinite(nu)) {
      ++rep.skipped;
      continue;
    }
    int& gated_in_a_row = consecutive_gated_[static_cast<std::size_t>(j)];
    if (!(nu * nu / s <= opt_.gate)) {
      ++gated_in_a_row;
      if (gated_in_a_row < opt_.lockout || !(s - r > 0)) {
        ++rep.gated;
        continue;
      }
      // Lock-out: P (and with it C and S - R, to first order) inflated by kappa so that this
      // reading lies on the gate, as in the EKF.
      const double kappa = (nu * nu / opt_.gate - r) / (s - r);
      P_ *= kappa;
      P_prior_ *= kappa;
      C_ *= kappa;
      for (Eigen::Index a = 0; a < mz; ++a) {
        if (!candidate_[a]) continue;
        for (Eigen::Index b = 0; b < mz; ++b) {
          if (!candidate_[b]) continue;
          const double rab = a == b ? m.sigma[a] * m.sigma[a] : 0.0;
          S_(a, b) = (S_(a, b) - rab) * kappa + rab;
        }
      }
      gated_in_a_row = 0;
      ++rep.lockout_recoveries;
    } else {
      gated_in_a_row = 0;
    }
    used_[na++] = static_cast<int>(j);
  }
  if (na == 0) return rep;
  // S_AA = L_S L_S^T; W = L_S^-1 C_A^T, y = L_S^-1 nu_A: x += W^T y, P -= W^T W, nis = y^T y.
  for (Eigen::Index a = 0; a < na; ++a) {
    nuA_[a] = m.z[used_[a]] - zbar_[used_[a]];
    for (Eigen::Index b = 0; b <= a; ++b) SA_(a, b) = S_(used_[a], used_[b]);
  }
  if (!choleskyInPlace(SA_.topLeftCorner(na, na))) {
    rep.update_rejected = true;
    return rep;
  }
  for (Eigen::Index a = 0; a < na; ++a) {
    const double l = SA_(a, a);
    double y = nuA_[a];
    for (Eigen::Index b = 0; b < a; ++b) y -= SA_(a, b) * nuA_[b];
    nuA_[a] = y / l;
    for (Eigen::Index i = 0; i < n; ++i) {
      double w = C_(i, used_[a]);
      for (Eigen::Index b = 0; b < a; ++b) w -= SA_(a, b) * work_(b, i);
      work_(a, i) = w / l;
    }
  }
  for (Eigen::Index a = 0; a < na; ++a) {
    rep.nis += nuA_[a] * nuA_[a];
    for (Eigen::Index i = 0; i < n; ++i) x_[i] += work_(a, i) * nuA_[a];
  }
  for (Eigen::Index c2 = 0; c2 < n; ++c2)
    for (Eigen::Index r = c2; r < n; ++r) {
      double d = 0.0;
      for (Eigen::Index a = 0; a < na; ++a) d += work_(a, r) * work_(a, c2);
      P_(r, c2) = P_(c2, r) = 0.5 * (P_(r, c2) + P_(c2, r)) - d;
    }
  rep.used = static_cast<int>(na);
  // Clamp tiny variances, and check P stays finite and positive definite.
  for (Eigen::Index i = 0; i < n; ++i) P_(i, i) = std::max(P_(i, i), opt_.min_variance);
  for (Eigen::Index c2 = 0; c2 < n; ++c2)
    for (Eigen::Index r = c2; r < n; ++r) L_(r, c2) = P_(r, c2);
  if (!x_.allFinite() || !P_.allFinite() || !choleskyInPlace(L_)) {
    x_ = x_prior_;
    P_ = P_prior_;
    rep.update_rejected = true;
    rep.used = 0;
    rep.nis = 0.0;
  }
  return rep;
}

}  // namespace itasc
