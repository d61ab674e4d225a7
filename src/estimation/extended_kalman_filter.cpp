#include <cmath>
#include <stdexcept>

#include "itasc/estimation/estimator.hpp"
#include "itasc/estimation/gaussian_prior.hpp"
#include "itasc/solver/cholesky.hpp"
#include "itasc/solver/symmetric_eigen.hpp"

namespace itasc {

ExtendedKalmanFilter::ExtendedKalmanFilter(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance,
                                           const Eigen::VectorXd& fading_factor,
                                           const Eigen::VectorXd& process_noise, int max_measurements,
                                           const EstimatorOptions& options)
    : opt_(options) {
  const Eigen::Index n = mean.size();
  checkGaussianPrior("ExtendedKalmanFilter", mean, covariance, fading_factor, process_noise, opt_);
  consecutive_gated_.assign(static_cast<std::size_t>(std::max(max_measurements, 0)), 0);
  if (opt_.lockout < 1) throw std::invalid_argument("lockout must be at least 1");
  fading_ = fading_factor;
  q_ = process_noise.cwiseAbs2();
  lambda_ = Eigen::VectorXd::Ones(n);
  dx_.resize(n);
  k_.resize(n);
  h_.resize(n);
  ph_.resize(n);
  tmp_.resize(n, n);
  HP_.resize(n, n);
  information_ = Eigen::MatrixXd::Zero(n, n);
  unseen_ = Eigen::MatrixXd::Zero(n, n);
  info_work_.resize(n, n);
  info_vectors_.resize(n, n);
  info_values_.resize(n);
  if (n > 64) throw std::invalid_argument("at most 64 estimated coordinates");
  reset(mean, covariance);
}

void ExtendedKalmanFilter::reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  x_.resize(mean.size());  // configuration time: the sizes are set here
  P_.resize(covariance.rows(), covariance.cols());
  if (!restart(mean, covariance))
    throw std::invalid_argument("ExtendedKalmanFilter: the initial mean must be finite and the covariance positive definite");
}

bool ExtendedKalmanFilter::restart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) {
  if (mean.size() != x_.size() || covariance.rows() != P_.rows() || covariance.cols() != P_.cols()) return false;
  if (!mean.allFinite() || !covariance.allFinite()) return false;
  HP_ = covariance;  // its symmetric part, exactly symmetric from here on, is checked and kept
  for (Eigen::Index c = 0; c < HP_.cols(); ++c)
    for (Eigen::Index r = c + 1; r < HP_.rows(); ++r) HP_(c, r) = HP_(r, c) = 0.5 * (covariance(r, c) + covariance(c, r));
  tmp_ = HP_;
  if (!choleskyInPlace(tmp_)) return false;
  x_ = mean;
  P_ = HP_;
  x_prior_ = mean;
  P_prior_ = HP_;
  return true;
}

void ExtendedKalmanFilter::predict(double dt, const Eigen::VectorXd& velocity) {
  if (!(dt > 0) || !std::isfinite(dt)) return;
  // Lambda_ii = sqrt(lambda^(dt / T)) and the information's decay, cached for a fixed cycle
  // time: a dt from differences of times moves in its last bits, which changes them by less
  // than rounding (relative 1e-12 of dt: 1e-12 dt / T ln(lambda)).
  if (!(std::abs(dt - last_dt_) <= 1e-12 * dt)) {
    for (Eigen::Index i = 0; i < x_.size(); ++i) lambda_[i] = std::sqrt(std::pow(fading_[i], dt / opt_.fading_period));
    info_decay_ = std::exp(-dt / opt_.observability_window);
    last_dt_ = dt;
  }
  information_ *= info_decay_;
  x_.noalias() += dt * velocity;
  for (Eigen::Index c = 0; c < P_.cols(); ++c)
    for (Eigen::Index r = 0; r < P_.rows(); ++r) P_(r, c) *= lambda_[r] * lambda_[c];
  P_.diagonal() += dt * q_;
}

EstimatorReport ExtendedKalmanFilter::correct(MeasurementFunction& h, LinearizedMeasurements& m) {
  using SO = EstimatorOptions::SecondOrder;
  const bool due = opt_.second_order == SO::On ||
                   (opt_.second_order == SO::Auto && (second_order_ratio_ > opt_.second_order_threshold ||
                                                      cycles_since_hessian_ >= opt_.second_order_recheck));
  m.has_hessian = due && m.valid.any();
  if (m.has_hessian) cycles_since_hessian_ = 0;
  else ++cycles_since_hessian_;
  m.relinearized = false;
  if (!h.linearize(x_, m.has_hessian, m)) {  // no model at the mean: nothing to update with
    EstimatorReport none;
    for (Eigen::Index j = 0; j < m.valid.size(); ++j) none.skipped += m.valid[j] != 0;
    return none;
  }
  EstimatorReport rep = correct(static_cast<const LinearizedMeasurements&>(m));
  // Iterated update while the measurement model is markedly non-linear over the uncertainty:
  // re-linearise at the new estimate and redo the update from the prior (Gauss-Newton on the MAP).
  if (!m.has_hessian || second_order_ratio_ <= opt_.second_order_threshold) return rep;
  for (int it = 1; it < opt_.iterations && rep.used > 0; ++it) {
    m.x_lin = x_;
    if (!h.linearize(m.x_lin, true, m)) break;
    m.relinearized = true;
    rep = correct(static_cast<const LinearizedMeasurements&>(m));
    if ((x_ - m.x_lin).cwiseAbs().maxCoeff() < 1e-10) break;
  }
  return rep;
}

EstimatorReport ExtendedKalmanFilter::correct(const LinearizedMeasurements& m) {
  // One body, compiled for the small state sizes of tasks at fixed size (unrolled, no loop
  // bookkeeping) and for any other size at run-time size.
  switch (x_.size()) {
    case 1: return correctSized<1>(m);
    case 2: return correctSized<2>(m);
    case 3: return correctSized<3>(m);
    case 4: return correctSized<4>(m);
    case 5: return correctSized<5>(m);
    case 6: return correctSized<6>(m);
    case 7: return correctSized<7>(m);
    case 8: return correctSized<8>(m);
    default: return correctSized<Eigen::Dynamic>(m);
  }
}

namespace {
// Work space of the update at state size N: on the stack at a fixed size (the compiler then
// knows it aliases nothing), else the filter's own pre-allocated storage.
template <int N>
auto workVector(Eigen::VectorXd& storage) {
  if constexpr (N == Eigen::Dynamic)
    return Eigen::Map<Eigen::VectorXd>(storage.data(), storage.size());
  else
    return Eigen::Matrix<double, N, 1>();
}
template <int N>
auto workMatrix(Eigen::MatrixXd& storage) {
  if constexpr (N == Eigen::Dynamic)
    return Eigen::Map<Eigen::MatrixXd>(storage.data(), storage.rows(), storage.cols());
  else
    return Eigen::Matrix<double, N, N>();
}
}  // namespace

template <int N>
EstimatorReport ExtendedKalmanFilter::correctSized(const LinearizedMeasurements& m) {
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  const Eigen::Index n = N == Eigen::Dynamic ? x_.size() : N;  // a constant for the loops below
  Eigen::Map<Vec> x(x_.data(), n), x_prior(x_prior_.data(), n), dx(dx_.data(), n);
  Eigen::Map<Mat> P(P_.data(), n, n), P_prior(P_prior_.data(), n, n), information(information_.data(), n, n);
  auto k = workVector<N>(k_);
  auto ph = workVector<N>(ph_);
  auto h = workVector<N>(h_);
  auto work = workMatrix<N>(tmp_);
  const Eigen::VectorXd& z = m.z;
  const Eigen::VectorXd& zhat = m.zhat;
  const Eigen::VectorXd& sigma = m.sigma;
  const Eigen::VectorXi& valid = m.valid;
  EstimatorReport rep;
  if (m.has_hessian) second_order_ratio_ = 0.0;
  if (m.relinearized) {  // a further iteration of this cycle's update: restart from its prior
    x = x_prior;
    P = P_prior;
    dx = x_prior - m.x_lin;  // the prediction h(x_lin) + H (x - x_lin) at x = prior + dx
  } else {
    x_prior = x;
    P_prior = P;
    dx.setZero();
  }
  // Sequential scalar updates with one linearisation (equivalent to the batch update for a
  // diagonal R): the prediction of later rows is moved by H_i dx, the change so far.
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    if (!valid[i] || !std::isfinite(z[i]) || !std::isfinite(zhat[i])) {
      ++rep.skipped;
      continue;
    }
    h = m.H.row(i).transpose();
    const double r = sigma[i] * sigma[i];
    ph.noalias() = P.lazyProduct(h);
    double s = h.dot(ph) + r;
    double bias = 0.0;
    if (m.has_hessian) {  // Gaussian second-order filter: E[z] and var[z] to second order
      const auto Hess = m.hessian.block(i * n, 0, n, n);
      HP_.noalias() = Hess * P_;
      bias = 0.5 * HP_.trace();
      const double second = 0.5 * HP_.cwiseProduct(HP_.transpose()).sum();
      s += second;
      second_order_ratio_ = std::max(second_order_ratio_, second / r);
    }
    const double nu = z[i] - zhat[i] - bias - h.dot(dx);
    if (!(s > 0) || !std::isfinite(s)) {
      ++rep.skipped;
      continue;
    }
    double d2 = nu * nu / s;
    int& gated_in_a_row = consecutive_gated_[static_cast<std::size_t>(i)];
    if (!(d2 <= opt_.gate)) {
      if (!m.relinearized) ++gated_in_a_row;
      if (gated_in_a_row < opt_.lockout) {
        ++rep.gated;
        continue;
      }
      // Lock-out: inflate P by kappa so that this reading lies on the gate, then use it. With
      // s = (h^T P h + second-order term) + r, the part of s that P carries scales by kappa
      // (the second-order term, of order P^2, is taken along linearly), and nu^2 / s' = gate
      // for s' = (s - r) kappa + r, i.e. kappa = (nu^2 / gate - r) / (s - r) (> 1: nu^2 /
      // gate > s). A reading about which P says nothing (s - r = 0) cannot be reached so.
      if (!(s - r > 0)) {
        ++rep.gated;
        continue;
      }
      const double kappa = (nu * nu / opt_.gate - r) / (s - r);
      P *= kappa;
      P_prior *= kappa;
      ph *= kappa;
      s = (s - r) * kappa + r;
      d2 = nu * nu / s;
      gated_in_a_row = 0;
      ++rep.lockout_recoveries;
    } else if (!m.relinearized) {
      gated_in_a_row = 0;
    }
    k = ph / s;
    x.noalias() += k * nu;
    dx.noalias() += k * nu;
    // Joseph form P = (I - k h) P (I - k h)^T + k r k^T, expanded for a scalar reading
    // (valid for any gain k, O(n^2)):
    //   P - k (P h)^T - (P h) k^T + (h P h^T + r) k k^T,
    // on the lower triangle, mirrored: P stays exactly symmetric.
    const double s_lin = h.dot(ph) + r;
    for (Eigen::Index c = 0; c < n; ++c)
      for (Eigen::Index rr = c; rr < n; ++rr) P(c, rr) = P(rr, c) += -k[rr] * ph[c] - ph[rr] * k[c] + s_lin * k[rr] * k[c];
    rep.nis += d2;
    ++rep.used;
    if (!m.relinearized)  // the reading's information h^T h / r
      for (Eigen::Index c = 0; c < n; ++c)
        for (Eigen::Index rr = c; rr < n; ++rr) information(c, rr) = information(rr, c) += h[rr] * h[c] / r;
  }
  // Observability monitor (bounded: one n x n eigen-decomposition every observability_check).
  if (!m.relinearized && ++updates_since_check_ >= opt_.observability_check) {
    updates_since_check_ = 0;
    info_work_ = information_;
    (void)symmetricEigen(info_work_, info_values_, info_vectors_);
    const auto& ev = info_values_;
    const double top = std::max(ev[n - 1], 0.0);
    unseen_count_ = 0;
    unobservable_ = 0;
    for (Eigen::Index c = 0; c < n && top > 0; ++c) {
      if (ev[c] > opt_.observability_threshold * top) break;
      unseen_.col(unseen_count_++) = info_vectors_.col(c);
      for (Eigen::Index j = 0; j < n; ++j)
        if (std::abs(info_vectors_(j, c)) > 0.3) unobservable_ |= (std::uint64_t{1} << j);
    }
  }
  rep.unobservable = unobservable_;
  if (rep.used == 0) return rep;
  // Clamp tiny variances, and check P stays finite and positive definite (P is symmetric).
  for (Eigen::Index i = 0; i < n; ++i) P(i, i) = std::max(P(i, i), opt_.min_variance);
  work = P;
  if (!x.allFinite() || !P.allFinite() || !choleskyInPlace(work)) {
    x = x_prior;
    P = P_prior;
    rep.update_rejected = true;
    rep.used = 0;
  }
  return rep;
}

}  // namespace itasc
