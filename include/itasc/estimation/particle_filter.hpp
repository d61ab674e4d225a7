#pragma once
// Particle filter on the estimated uncertainty coordinates (issue 12, item 3; docs/estimation.md
// "Particle filter"), for static and slowly varying chi_u. The model equations are those of
// estimator.hpp:
//
//   process:      x[k+1] = x[k] + v dt + w,  w ~ N(0, Q dt)   (each particle moved, and drawn
//                 noise added on the states with process noise);
//                 fading: P <- Lambda P Lambda becomes x_i <- xbar + Lambda (x_i - xbar), the
//                 cloud spread about its mean by the same factors
//   measurement:  z = h(x) + v,  v ~ N(0, R),  R = diag(sigma^2),  h through the loops
//   likelihood:   p(z | x_i) = prod_j N(z_j; h_j(x_i), sigma_j^2) over the readings used, and 0
//                 where h has no value at x_i (a loop of a used reading does not close there:
//                 the physical constraint itself)
//
// N particles x_i with normalised weights w_i, drawn from the prior N(x0, P0) at construction
// (and at reset/restart).
//
// Update (correct), bounded work: at most `tempering_stages` stages, each N evaluations of h
// (MeasurementFunction::evaluate) plus O(N n^2). One reading of 0.5 mm against a prior of
// 0.3 m leaves a handful of particles with weight at the first update; so each stage is a step
// of adaptive tempering (progressive correction, Musso, Oudjane and Le Gland 2001): with
// l_i = log p(z | x_i), the weights become w_i p(z | x_i)^phi with the largest phi in (0, r]
// (r: the exponent not yet taken, 1 at the start of a cycle) whose conditional effective
// sample size N (sum w_i u_i)^2 / sum w_i u_i^2, u_i = exp(phi l_i), stays at or above
// tempering_ess N (bisection on log2 phi, 8 steps). Between stages the cloud is resampled and
// moved (below) and h evaluated again at the moved particles. The exponent still untaken when the
// stages run out is left out: that cycle's readings count as if their sigma were
// sigma / sqrt(phi) (rep.tempering = the exponent taken). The filter then uses less information
// than it has, never more: with 1 kHz readings it takes the whole likelihood (phi = 1) once the
// cloud has shrunk to where the readings are no longer sharp against it.
//
// Resampling: systematic (one uniform draw, Kitagawa 1996), when the ESS 1 / sum w_i^2 falls
// below resample_ess N, and between tempering stages. Static parameters: after each resampling
// one move per particle, the Liu-West kernel (Liu and West 2001) as a Metropolis-Hastings
// proposal (resample-move, Gilks and Berzuini 2001): with discount delta,
// a = (3 delta - 1) / (2 delta), h^2 = 1 - a^2 and xbar, V = L L^T the weighted mean and
// covariance before resampling, x' = a x + (1 - a) xbar + h L e, e ~ N(0, I), accepted with
// probability min(1, pi(x') q(x | x') / (pi(x) q(x' | x))), pi(x) = N(x; m0, P0) p(z | x)^phi,
// where (m0, P0) are the cloud's mean and covariance at the start of this cycle's update and phi
// the exponent taken so far in it (N more evaluations of h). The cloud does not collapse to a
// few values, and the move leaves the tempered posterior invariant where the cloud before the
// cycle is Gaussian (exact at the first update from the Gaussian prior; an approximation later).
// The plain Liu-West kernel (shrinkage towards the mean, no acceptance step) was tried first:
// on a thin curved posterior (a barrel through one beam) it pulls the particles off the ridge
// towards the mean and shrinks the posterior's standard deviations to 40% (tested against a
// grid posterior).
//
// Gate: each reading alone against the cloud's predictive distribution (mean and variance of
// h_j(x_i) over the weighted particles, plus sigma_j^2), nu^2 / S > gate rejects it, with the
// lock-out of the Kalman filters: after `lockout` consecutive gated readings of one measurement
// the cloud is spread about its mean by sqrt(kappa), kappa = (nu^2 / gate - r) / (S - r), at the
// end of the cycle, so that the next such reading lies on the gate.
//
// Reports: mean() and covariance() are the weighted mean and covariance of the particles (the
// diagonal clamped at min_variance); rep.ess the ESS after the update. If no particle has
// likelihood above 0 the update is undone (update_rejected). Deterministic given `seed`
// (RandomStream). Construction allocates; predict, correct and restart neither allocate nor
// throw.

#include <vector>

#include "itasc/estimation/estimator.hpp"
#include "itasc/estimation/random.hpp"

namespace itasc {

class ParticleFilter final : public Estimator {
 public:
  /// As ExtendedKalmanFilter's, with options.particles, resample_ess, tempering_ess,
  /// tempering_stages, liu_west_discount and seed. Throws std::invalid_argument on bad sizes or
  /// values (particles below 1 or above 1e6, fractions outside (0, 1], stages outside 1..100,
  /// a discount outside (1/3, 1)).
  ParticleFilter(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance, const Eigen::VectorXd& fading_factor,
                 const Eigen::VectorXd& process_noise, int max_measurements, const EstimatorOptions& options);

  void predict(double dt, const Eigen::VectorXd& velocity) override;
  /// h is linearised first at the mean (m holds zhat and H there on return), then evaluated
  /// at every particle in each tempering stage.
  EstimatorReport correct(MeasurementFunction& h, LinearizedMeasurements& m) override;
  double secondOrderRatio() const override { return 0.0; }
  const Eigen::MatrixXd& unseenDirections(int& count) const override {
    count = 0;
    return unseen_;
  }
  const Eigen::VectorXd& mean() const override { return mean_; }
  const Eigen::MatrixXd& covariance() const override { return P_; }
  /// Draws the particles from N(mean, covariance) (the stream restarted from the seed).
  void reset(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) override;
  /// The same in the cycle, the stream continued.
  bool restart(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance) override;
  const char* name() const override { return "particle"; }
  bool evaluatesAwayFromMean() const override { return true; }
  bool innovationsChiSquared() const override { return false; }

  int size() const { return static_cast<int>(X_.cols()); }
  /// The particles (n x N, one per column) and their normalised weights.
  const Eigen::MatrixXd& particles() const { return X_; }
  const Eigen::VectorXd& weights() const { return w_; }
  /// Effective sample size 1 / sum w_i^2 now.
  double ess() const { return ess_; }
  /// Moves accepted in the last correct() (Metropolis-Hastings, after each resampling).
  long movesAccepted() const { return moves_accepted_; }

 private:
  bool draw(const Eigen::VectorXd& mean, const Eigen::MatrixXd& covariance);
  void computeMoments();           ///< mean_, P_ (clamped) from X_, w_
  void weightedMoments();          ///< mean_, V_ (unclamped) from X_, w_
  /// Systematic resampling, then one Metropolis-Hastings move per particle with the Liu-West
  /// kernel as proposal, targeting N(m0, P0) p(z | x)^phi (phi: the exponent taken this cycle).
  void resampleAndMove(MeasurementFunction& h, LinearizedMeasurements& m, double phi);
  double logPrior0(const Eigen::VectorXd& x);  ///< log N(x; m0, P0) up to a constant
  double logLikelihood(MeasurementFunction& h, LinearizedMeasurements& m, const Eigen::VectorXd& x);
  /// Log-likelihood of each particle over the readings in use_ into ll_ (-inf: no value);
  /// with `store`, the predictions into Y_. Returns the number of particles with a value.
  int evaluateParticles(MeasurementFunction& h, LinearizedMeasurements& m, bool store);
  double conditionalEss(double phi, double lmax) const;
  void normaliseWeights();         ///< w_ from logw_, ess_

  EstimatorOptions opt_;
  RandomStream rng_;
  Eigen::MatrixXd X_, Xnew_, Y_, P_, V_, L_, H0_, unseen_;
  Eigen::VectorXd w_, logw_, ll_, llnew_, mean_, m0_, fading_, q_, lambda_, zhat0_, tmp_, e_, r_;
  Eigen::VectorXd xo_, sqrt_w_;
  long moves_accepted_ = 0;
  Eigen::MatrixXd L0_;  // Cholesky factor of the cloud's covariance at the start of correct()
  Eigen::VectorXi use_, idx_;
  std::vector<int> consecutive_gated_;
  double ess_ = 0.0, last_dt_ = -1.0, a_ = 1.0, hk_ = 0.0;
  bool fades_ = false;
  bool from_prior_ = true;  // no update since the particles were drawn from a Gaussian
};

}  // namespace itasc
