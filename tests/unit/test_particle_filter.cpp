// The particle filter, the hand-over and the multi-hypothesis start (issue 12, items 3, 5, 6)
// against independent references: a grid-based Bayes posterior by numerical integration (a
// barrel's position seen through one beam), the exact Kalman filter on a linear model (for the
// hand-over), determinism given the seed, likelihood 0 where the loop does not close, and the
// allocation-free cycle (the counting allocator) in the filters and in Controller::step.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "alloc_counter.hpp"
#include "itasc/estimation/hand_over_estimator.hpp"
#include "itasc/estimation/make_estimator.hpp"
#include "itasc/estimation/multi_hypothesis_start.hpp"
#include "itasc/estimation/particle_filter.hpp"
#include "itasc/estimation/unscented_kalman_filter.hpp"
#include "itasc/io/task_file.hpp"
#include "itasc/runtime/controller.hpp"
#include "itasc/task/loop_closure.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

constexpr double kRadius = 0.285;

/// A vertical barrel of radius R at (x, y) = state, seen by one beam from the origin along +x:
/// the distance to the surface is x - sqrt(R^2 - y^2) where |y| < R (and the barrel is ahead);
/// elsewhere the beam misses, the loop has no solution: NaN, as the estimation stage reports it.
class OneBeamBarrel final : public MeasurementFunction {
 public:
  long calls = 0;
  static double distance(double x, double y) {
    if (!(std::abs(y) < kRadius)) return std::numeric_limits<double>::quiet_NaN();
    const double d = x - std::sqrt(kRadius * kRadius - y * y);
    return d > 0 ? d : std::numeric_limits<double>::quiet_NaN();
  }
  bool linearize(const Eigen::VectorXd& x, bool, LinearizedMeasurements& out) override {
    ++calls;
    const double s = std::sqrt(std::max(kRadius * kRadius - x[1] * x[1], 1e-12));
    for (Eigen::Index j = 0; j < out.zhat.size(); ++j) {  // every reading is this beam's
      out.zhat[j] = distance(x[0], x[1]);
      out.H(j, 0) = 1.0;
      out.H(j, 1) = x[1] / s;
    }
    return true;
  }
};

/// z = H x + c.
class LinearFunction final : public MeasurementFunction {
 public:
  Eigen::MatrixXd H;
  Eigen::VectorXd c;
  bool linearize(const Eigen::VectorXd& x, bool, LinearizedMeasurements& out) override {
    out.zhat.noalias() = H * x;
    out.zhat += c;
    out.H = H;
    return true;
  }
};

struct GridPosterior {
  Eigen::Vector2d mean;
  Eigen::Matrix2d cov;
  Eigen::Matrix2d se_cov_unit;  ///< sqrt(Var[(x_i - mu_i)(x_j - mu_j)]): the standard error of cov(i, j) times sqrt(N)
  double missed_prior_mass = 0;
};

/// prior N(mu, diag(s^2)) times N(z; distance(x, y), sigma^2), by numerical integration: y on
/// a uniform grid of 4000 points over (-R, R) (the likelihood is 0 outside), and for each y, x
/// on 241 points over +-12 sigma about the ridge x = z + sqrt(R^2 - y^2) (the likelihood is
/// below e^-72 outside): the trapezoid rule's error is far below the Monte Carlo error.
GridPosterior gridPosterior(const Eigen::Vector2d& mu, const Eigen::Vector2d& s, double z, double sigma) {
  const int ny = 4000, nx = 241;
  double w = 0;
  Eigen::Vector2d m1 = Eigen::Vector2d::Zero();
  Eigen::Matrix2d m2 = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d m4 = Eigen::Matrix2d::Zero();
  struct Pt { double x, y, p; };
  std::vector<Pt> pts;
  pts.reserve(static_cast<std::size_t>(ny) * nx);
  const double dy = 2 * kRadius / ny;
  for (int a = 0; a < ny; ++a) {
    const double y = -kRadius + (a + 0.5) * dy;
    const double ridge = z + std::sqrt(kRadius * kRadius - y * y);
    const double dx = 24 * sigma / (nx - 1);
    for (int b = 0; b < nx; ++b) {
      const double x = ridge - 12 * sigma + b * dx;
      const double d = OneBeamBarrel::distance(x, y);
      if (!std::isfinite(d)) continue;
      const double tw = (b == 0 || b == nx - 1) ? 0.5 : 1.0;
      const double lp = -0.5 * (std::pow((x - mu[0]) / s[0], 2) + std::pow((y - mu[1]) / s[1], 2) +
                                std::pow((z - d) / sigma, 2));
      const double p = tw * std::exp(lp) * dx * dy;
      pts.push_back({x, y, p});
      w += p;
      m1 += p * Eigen::Vector2d(x, y);
    }
  }
  GridPosterior g;
  g.mean = m1 / w;
  for (const Pt& q : pts) {
    const Eigen::Vector2d e(q.x - g.mean[0], q.y - g.mean[1]);
    m2 += q.p * e * e.transpose();
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j) m4(i, j) += q.p * std::pow(e[i] * e[j], 2);
  }
  g.cov = m2 / w;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) g.se_cov_unit(i, j) = std::sqrt(m4(i, j) / w - g.cov(i, j) * g.cov(i, j));
  return g;
}

EstimatorOptions particleOptions(int particles, int stages, std::uint64_t seed) {
  EstimatorOptions o;
  o.type = EstimatorOptions::Type::Particle;
  o.particles = particles;
  o.tempering_stages = stages;
  o.seed = seed;
  o.gate = 1e300;
  return o;
}

// One reading z = 1.0724 m (sigma 0.5 mm) of the barrel at (x, y), prior N((1.3, 0.1),
// diag(0.05^2, 0.1^2)): the posterior is a thin curved ridge (a banana) cut off where the beam
// misses (|y| >= R, 3.2% of the prior's mass). The one reading's likelihood is 100 times
// narrower than the prior: the filter takes it in adaptive tempering stages (up to 40 in this
// one update), resampling and moving the cloud (Liu-West proposals, Metropolis-Hastings
// accepted) between stages.
// Reference: gridPosterior. Claim: with N = 4000 particles the mean and covariance entries lie
// within 4 Monte-Carlo standard errors of the grid's, the standard error taken as that of N/16
// independent draws from the posterior, sqrt(var / (N / 16)) for the mean and
// sqrt(Var[(x_i - mu_i)(x_j - mu_j)] / (N / 16)) for the covariance, in each of 10 seeds (1 to
// 10). The factor 16 (standard errors 4 times those of independent draws) is for the
// correlations that resampling and the moves leave; it is itself checked: the spread of the
// 10 seeds' means must stay below 1.5 of those standard errors (measured when written: 3.4 and
// 2.4 times the independent-draw error in x and y, i.e. below the allowed 4).
TEST(ParticleFilterMonteCarlo, PosteriorOfABarrelThroughOneBeamMatchesAGridBayesPosterior) {
  const Eigen::Vector2d mu(1.3, 0.1), s(0.05, 0.1);
  const double sigma = 5e-4, z = 1.32 - std::sqrt(kRadius * kRadius - 0.14 * 0.14);  // truth (1.32, 0.14)
  const GridPosterior g = gridPosterior(mu, s, z, sigma);
  const int N = 4000, seeds = 10;
  const double n_eff = N / 16.0;
  Eigen::Vector2d sum_mean = Eigen::Vector2d::Zero(), sum_mean2 = Eigen::Vector2d::Zero();
  for (int seed = 1; seed <= seeds; ++seed) {
    ParticleFilter pf(mu, Eigen::Vector2d(s.cwiseAbs2()).asDiagonal(), Eigen::VectorXd::Ones(2), Eigen::VectorXd::Zero(2), 1,
                      particleOptions(N, 40, static_cast<std::uint64_t>(seed)));
    OneBeamBarrel h;
    LinearizedMeasurements lm;
    lm.resize(1, 2);
    lm.z[0] = z;
    lm.sigma[0] = sigma;
    lm.valid.setOnes();
    const EstimatorReport rep = pf.correct(h, lm);
    ASSERT_EQ(rep.used, 1);
    ASSERT_NEAR(rep.tempering, 1.0, 1e-9) << "the whole likelihood in 40 stages, seed " << seed;
    EXPECT_GT(rep.resampled, 2) << "tempering stages, seed " << seed;
    EXPECT_LE(h.calls, 1 + 40L * N) << "bounded work";
    const Eigen::VectorXd m = pf.mean();
    const Eigen::MatrixXd P = pf.covariance();
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(m[i], g.mean[i], 4 * std::sqrt(g.cov(i, i) / n_eff)) << "mean " << i << ", seed " << seed;
      for (int j = 0; j <= i; ++j)
        EXPECT_NEAR(P(i, j), g.cov(i, j), 4 * g.se_cov_unit(i, j) / std::sqrt(n_eff)) << "cov " << i << j << ", seed " << seed;
    }
    sum_mean += m;
    sum_mean2 += m.cwiseAbs2();
    if (seed == 1)
      std::printf("one beam, grid posterior mean (%.5f, %.5f), sd (%.5f, %.5f), corr %.3f; particles (seed 1) mean "
                  "(%.5f, %.5f), sd (%.5f, %.5f), ESS %.0f of %d, %d resamplings\n",
                  g.mean[0], g.mean[1], std::sqrt(g.cov(0, 0)), std::sqrt(g.cov(1, 1)),
                  g.cov(0, 1) / std::sqrt(g.cov(0, 0) * g.cov(1, 1)), m[0], m[1], std::sqrt(P(0, 0)), std::sqrt(P(1, 1)),
                  rep.ess, N, rep.resampled);
  }
  const Eigen::Vector2d avg = sum_mean / seeds;
  const Eigen::Vector2d spread = (sum_mean2 / seeds - avg.cwiseAbs2()).cwiseMax(0).cwiseSqrt();
  std::printf("over %d seeds: mean of the means (%.5f, %.5f), spread (%.2e, %.2e) against sqrt(var / N) (%.2e, %.2e)\n",
              seeds, avg[0], avg[1], spread[0], spread[1], std::sqrt(g.cov(0, 0) / N), std::sqrt(g.cov(1, 1) / N));
  // The seeds' spread: the factor allowed for correlations (n_eff = N / 16) covers it.
  for (int i = 0; i < 2; ++i) EXPECT_LT(spread[i], 1.5 * std::sqrt(g.cov(i, i) / n_eff)) << i;
}

// With one stage and no resampling, a particle where the beam misses (|y| >= R: no loop
// closure) ends with weight exactly 0; the others keep positive weight.
TEST(ParticleFilter, ParticleWhoseLoopDoesNotCloseHasLikelihoodZero) {
  EstimatorOptions o = particleOptions(3000, 1, 3);
  o.resample_ess = 1e-9;  // never resample: the weights are what the update gave
  o.tempering_ess = 1e-6;
  const Eigen::Vector2d mu(1.3, 0.1);
  ParticleFilter pf(mu, Eigen::Vector2d(0.05 * 0.05, 0.15 * 0.15).asDiagonal(), Eigen::VectorXd::Ones(2),
                    Eigen::VectorXd::Zero(2), 1, o);
  OneBeamBarrel h;
  LinearizedMeasurements lm;
  lm.resize(1, 2);
  lm.z[0] = 1.07;
  lm.sigma[0] = 0.05;  // wide: most particles with a value keep some weight
  lm.valid.setOnes();
  const EstimatorReport rep = pf.correct(h, lm);
  ASSERT_EQ(rep.used, 1);
  ASSERT_EQ(rep.resampled, 0);
  int missed = 0;
  for (int i = 0; i < pf.size(); ++i) {
    const bool miss = !std::isfinite(OneBeamBarrel::distance(pf.particles()(0, i), pf.particles()(1, i)));
    missed += miss;
    if (miss) EXPECT_EQ(pf.weights()[i], 0.0) << i;
    else EXPECT_GT(pf.weights()[i], 0.0) << i;
  }
  EXPECT_GT(missed, 100);  // about 15% of the prior lies beyond |y| = R
  EXPECT_NEAR(pf.weights().sum(), 1.0, 1e-12);
  EXPECT_NEAR(rep.ess, 1.0 / pf.weights().squaredNorm(), 1e-9);
}

// The same seed gives the same particles, bit for bit, through predict (process noise,
// fading) and correct (resampling, kernel); another seed gives others.
TEST(ParticleFilter, DeterministicGivenTheSeed) {
  auto run = [](std::uint64_t seed) {
    EstimatorOptions o = particleOptions(500, 3, seed);
    ParticleFilter pf(Eigen::Vector2d(1.3, 0.1), Eigen::Vector2d(0.0025, 0.01).asDiagonal(), Eigen::Vector2d(1.1, 1.0),
                      Eigen::Vector2d(0.0, 0.01), 1, o);
    OneBeamBarrel h;
    LinearizedMeasurements lm;
    lm.resize(1, 2);
    lm.z[0] = 1.0724;
    lm.sigma[0] = 5e-4;
    lm.valid.setOnes();
    for (int k = 0; k < 20; ++k) {
      pf.predict(1e-3, Eigen::Vector2d(0.01, 0.0));
      (void)pf.correct(h, lm);
    }
    return Eigen::MatrixXd(pf.particles());
  };
  const Eigen::MatrixXd a = run(7), b = run(7), c = run(8);
  EXPECT_TRUE((a.array() == b.array()).all());
  EXPECT_FALSE((a.array() == c.array()).all());
}

// The moments that correct() and predict() report, against the weighted moments of the
// particles computed here by loops: after an update that leaves unequal weights (and weight 0
// where the beam misses), and after a prediction without process noise, whose moments follow in
// closed form (m + v dt, Lambda V Lambda) instead of a pass over the particles.
TEST(ParticleFilter, ReportedMomentsAreTheWeightedMomentsOfTheParticles) {
  EstimatorOptions o = particleOptions(2000, 1, 7);
  o.resample_ess = 1e-9;  // no resampling: unequal weights stay
  o.tempering_ess = 1e-6;
  o.min_variance = 0.0;
  const Eigen::Vector2d mu(1.3, 0.1);
  ParticleFilter pf(mu, Eigen::Vector2d(0.05 * 0.05, 0.15 * 0.15).asDiagonal(), Eigen::Vector2d(1.3, 1.05),
                    Eigen::VectorXd::Zero(2), 1, o);
  OneBeamBarrel h;
  LinearizedMeasurements lm;
  lm.resize(1, 2);
  lm.z[0] = 1.07;
  lm.sigma[0] = 0.02;
  lm.valid.setOnes();
  ASSERT_EQ(pf.correct(h, lm).used, 1);
  auto check = [&](const char* when) {
    Eigen::Vector2d m = Eigen::Vector2d::Zero();
    for (int i = 0; i < pf.size(); ++i) m += pf.weights()[i] * pf.particles().col(i);
    Eigen::Matrix2d V = Eigen::Matrix2d::Zero();
    for (int i = 0; i < pf.size(); ++i) {
      const Eigen::Vector2d e = pf.particles().col(i) - m;
      V += pf.weights()[i] * e * e.transpose();
    }
    EXPECT_LT((pf.mean() - m).cwiseAbs().maxCoeff(), 1e-13) << when;
    EXPECT_LT((pf.covariance() - V).cwiseAbs().maxCoeff(), 1e-13 * V.cwiseAbs().maxCoeff()) << when;
    EXPECT_EQ(pf.covariance(), pf.covariance().transpose()) << when;
  };
  ASSERT_LT(pf.ess(), 0.9 * pf.size());  // the weights are unequal
  check("after correct");
  for (int k = 0; k < 5; ++k) pf.predict(0.25, Eigen::Vector2d(0.4, -0.3));
  check("after 5 predictions with fading and a known velocity");
}

// Fading spreads the cloud about its mean exactly as P <- Lambda P Lambda; the known velocity
// moves the mean by v dt; process noise adds Q dt to the covariance (Monte Carlo, N = 20000:
// within 5 standard errors, sqrt(2 / N) relative).
TEST(ParticleFilter, PredictMatchesTheKalmanTimeUpdate) {
  EstimatorOptions o = particleOptions(20000, 1, 5);
  const Eigen::Vector2d x0(0.2, -0.1), fading(1.21, 1.0), q(0.0, 0.3), v(0.5, -0.2);
  Eigen::Matrix2d P0;
  P0 << 0.04, 0.01, 0.01, 0.02;
  ParticleFilter pf(x0, P0, fading, q, 1, o);
  const Eigen::Vector2d m0 = pf.mean();
  const Eigen::Matrix2d C0 = pf.covariance();
  const double dt = 0.5;
  pf.predict(dt, v);
  const Eigen::Vector2d lam(std::sqrt(std::pow(1.21, dt)), 1.0);
  EXPECT_NEAR(pf.mean()[0], m0[0] + v[0] * dt, 1e-12);  // no noise on state 0
  EXPECT_NEAR(pf.mean()[1], m0[1] + v[1] * dt, 5 * q[1] * std::sqrt(dt / 20000));
  // The spread part is exact (deterministic), the noise part statistical.
  Eigen::Matrix2d expect = lam.asDiagonal() * C0 * lam.asDiagonal();
  expect(1, 1) += q[1] * q[1] * dt;
  EXPECT_NEAR(pf.covariance()(0, 0), expect(0, 0), 1e-12);
  EXPECT_NEAR(pf.covariance()(1, 1), expect(1, 1), 5 * expect(1, 1) * std::sqrt(2.0 / 20000));
  EXPECT_NEAR(pf.covariance()(0, 1), expect(0, 1), 5 * std::sqrt(expect(0, 0) * expect(1, 1) / 20000));
}

TEST(ParticleFilter, BadOptionsThrowAndRestartChecks) {
  auto make = [](EstimatorOptions o) {
    return ParticleFilter(Eigen::VectorXd::Zero(2), Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Ones(2),
                          Eigen::VectorXd::Zero(2), 1, o);
  };
  EstimatorOptions o = particleOptions(0, 1, 1);
  EXPECT_THROW(make(o), std::invalid_argument);
  o = particleOptions(10, 0, 1);
  EXPECT_THROW(make(o), std::invalid_argument);
  o = particleOptions(10, 1, 1);
  o.liu_west_discount = 1.0;
  EXPECT_THROW(make(o), std::invalid_argument);
  o.liu_west_discount = 0.98;
  o.resample_ess = 0.0;
  EXPECT_THROW(make(o), std::invalid_argument);
  o.resample_ess = 0.5;
  ParticleFilter pf = make(o);
  Eigen::Matrix2d C;
  C << 1, 2, 2, 1;
  const Eigen::MatrixXd before = pf.particles();
  EXPECT_FALSE(pf.restart(Eigen::VectorXd::Ones(2), C));
  EXPECT_TRUE((pf.particles().array() == before.array()).all());
  EXPECT_TRUE(pf.restart(Eigen::VectorXd::Ones(2), Eigen::Matrix2d::Identity() * 1e-4));
  EXPECT_NEAR(pf.mean()[0], 1.0, 0.01);
}

// Hand-over: a particle filter for 0.1 s, then the EKF from the particles' mean and covariance,
// on a linear Gaussian model. After the hand-over the chain equals, to 1e-10, the exact Kalman
// filter started from the particles' mean and covariance at the hand-over.
// With covariance: prior, the same from the particles' mean and the prior's covariance P0.
void expectHandOverToTheKalmanFilter(bool prior_covariance) {
  EstimatorOptions o = particleOptions(2000, 10, 11);
  o.hand_over = true;
  o.hand_over_prior_covariance = prior_covariance;
  o.hand_over_to = EstimatorOptions::Type::Ekf;
  o.hand_over_after = 0.1;
  const Eigen::Vector2d x0(0.1, -0.2);
  const Eigen::Matrix2d P0 = Eigen::Vector2d(0.01, 0.04).asDiagonal();
  auto e = makeEstimator(x0, P0, Eigen::VectorXd::Ones(2), Eigen::VectorXd::Zero(2), 2, o);
  ASSERT_STREQ(e->name(), "particle+ekf");
  auto* chain = dynamic_cast<HandOverEstimator*>(e.get());
  ASSERT_NE(chain, nullptr);
  LinearFunction h;
  h.H.resize(2, 2);
  h.c = Eigen::Vector2d(0.0, 0.3);
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0, 1);
  const Eigen::Vector2d truth(0.12, -0.15);
  LinearizedMeasurements lm;
  lm.resize(2, 2);
  lm.sigma << 0.01, 0.02;
  lm.valid.setOnes();
  Eigen::VectorXd x;
  Eigen::MatrixXd P;
  int handed = 0;
  const double dt = 0.01;
  for (int k = 1; k <= 30; ++k) {
    const double a = 0.1 * k;
    h.H << std::cos(a), std::sin(a), 0.3, 1.0;
    for (int j = 0; j < 2; ++j) lm.z[j] = h.H.row(j).dot(truth) + h.c[j] + lm.sigma[j] * g(rng);
    e->predict(dt, Eigen::Vector2d::Zero());
    if (chain->handedOver() && x.size() == 0) {  // the hand-over: the reference starts here
      EXPECT_NEAR(chain->handOverTime(), 0.1, 1e-9);
      x = chain->first().mean();
      P = prior_covariance ? Eigen::MatrixXd(P0) : chain->first().covariance();
      if (prior_covariance) {
        EXPECT_GT((chain->first().covariance() - P).norm(), 1e-4);  // the two differ here
      }
      EXPECT_TRUE(matrixNear(e->mean(), x, 0.0));
      EXPECT_TRUE(matrixNear(e->covariance(), P, 0.0));
    }
    const EstimatorReport rep = e->correct(h, lm);
    handed += rep.handed_over;
    EXPECT_EQ(rep.handed_over, k == 10) << k;
    if (x.size() == 0) {
      EXPECT_GT(rep.ess, 0.0) << "the particle filter reports its ESS";
      continue;
    }
    const Eigen::MatrixXd R = lm.sigma.cwiseAbs2().asDiagonal();
    const Eigen::MatrixXd K = P * h.H.transpose() * (h.H * P * h.H.transpose() + R).inverse();
    x += K * (lm.z - h.H * x - h.c);
    P = (Eigen::Matrix2d::Identity() - K * h.H) * P;
    P = 0.5 * (P + P.transpose()).eval();
    EXPECT_TRUE(matrixNear(e->mean(), x, 1e-10)) << k;
    EXPECT_TRUE(matrixNear(e->covariance(), P, 1e-10)) << k;
  }
  EXPECT_EQ(handed, 1);
}

TEST(HandOverEstimator, HandsTheParticlesMeanAndCovarianceToTheKalmanFilter) { expectHandOverToTheKalmanFilter(false); }

TEST(HandOverEstimator, HandsTheParticlesMeanAndThePriorsCovarianceToTheKalmanFilter) {
  expectHandOverToTheKalmanFilter(true);
}

// The divergence monitor's recovery of a hand-over chain (Estimator::recover): back to the
// first stage from the given prior (its draw equals a fresh restart of that stage), handed over
// again `after` seconds later; a plain restart() only restarts the active stage.
TEST(HandOverEstimator, RecoverGoesBackToTheFirstStageAndHandsOverAgain) {
  EstimatorOptions o = particleOptions(500, 10, 11);
  o.hand_over = true;
  o.hand_over_to = EstimatorOptions::Type::Ekf;
  o.hand_over_after = 0.1;
  const Eigen::Vector2d x0(0.1, -0.2), x1(0.3, 0.1);
  const Eigen::Matrix2d P0 = Eigen::Vector2d(0.01, 0.04).asDiagonal();
  auto e = makeEstimator(x0, P0, Eigen::VectorXd::Ones(2), Eigen::VectorXd::Zero(2), 2, o);
  auto* chain = dynamic_cast<HandOverEstimator*>(e.get());
  ASSERT_NE(chain, nullptr);
  const double dt = 0.01;
  for (int k = 1; k <= 12; ++k) e->predict(dt, Eigen::Vector2d::Zero());
  ASSERT_TRUE(chain->handedOver());
  EXPECT_TRUE(e->restart(x1, P0));
  EXPECT_TRUE(chain->handedOver()) << "restart keeps the active stage";
  EXPECT_TRUE(matrixNear(e->mean(), x1, 0.0));
  const Eigen::VectorXd mean = x1;
  const Eigen::MatrixXd prior = 4.0 * P0;
  AllocationGuard guard;
  const bool recovered = e->recover(mean, prior);
  guard.release();
  EXPECT_EQ(guard.count(), 0u);
  ASSERT_TRUE(recovered);
  EXPECT_FALSE(chain->handedOver()) << "recover goes back to the first stage";
  // The first stage's state is a fresh draw from the new prior: its sample mean within 4
  // standard errors (500 particles) of x1.
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(e->mean()[i], x1[i], 4.0 * std::sqrt(4.0 * P0(i, i) / 500.0)) << i;
  EXPECT_FALSE(e->recover(x1, -P0)) << "a prior that is not positive definite is refused";
  EXPECT_FALSE(chain->handedOver());
  int k = 0;
  while (!chain->handedOver() && k < 100) {
    e->predict(dt, Eigen::Vector2d::Zero());
    ++k;
  }
  EXPECT_EQ(k, 10) << "handed over again 0.1 s after the recovery";
  EXPECT_NEAR(chain->handOverTime(), 0.22, 1e-9);
}

/// z1 = x^2 (sharp), z2 = x (weak): z1 alone cannot tell +x from -x.
class SquareAndWeakLinear final : public MeasurementFunction {
 public:
  bool linearize(const Eigen::VectorXd& x, bool, LinearizedMeasurements& out) override {
    out.zhat[0] = x[0] * x[0];
    out.zhat[1] = x[0];
    out.H(0, 0) = 2 * x[0];
    out.H(1, 0) = 1.0;
    return true;
  }
};

// Two modes: the truth is x = 0.5, the prior N(-0.3, 0.4^2); z1 = x^2 with sigma 0.005, z2 = x
// with sigma 1, 300 cycles. A single UKF from the prior's mean locks onto the mirror image
// -0.5 (z2 is too weak to pull it across); the multi-hypothesis start (16 UKFs from draws over
// the prior, seed 1) keeps one near +0.5 by its accumulated innovation likelihood.
TEST(MultiHypothesisStart, KeepsTheHypothesisOfTheTrueModeWhereOneFilterLocksOntoTheMirror) {
  EstimatorOptions o;
  o.type = EstimatorOptions::Type::MultiHypothesis;
  o.hypotheses = 16;
  o.gate = 1e300;
  const Eigen::VectorXd x0 = Eigen::VectorXd::Constant(1, -0.3);
  const Eigen::MatrixXd P0 = Eigen::MatrixXd::Constant(1, 1, 0.16);
  auto mh = makeEstimator(x0, P0, Eigen::VectorXd::Ones(1), Eigen::VectorXd::Zero(1), 2, o);
  ASSERT_STREQ(mh->name(), "multi_hypothesis");
  o.type = EstimatorOptions::Type::Ukf;
  auto ukf = makeEstimator(x0, P0, Eigen::VectorXd::Ones(1), Eigen::VectorXd::Zero(1), 2, o);
  SquareAndWeakLinear h;
  std::mt19937 rng(4);
  std::normal_distribution<double> g(0, 1);
  LinearizedMeasurements lm;
  lm.resize(2, 1);
  lm.sigma << 0.005, 1.0;
  lm.valid.setOnes();
  int alive = 0;
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(1);
  for (int k = 0; k < 300; ++k) {
    lm.z << 0.25 + lm.sigma[0] * g(rng), 0.5 + lm.sigma[1] * g(rng);
    mh->predict(1e-3, v);
    ukf->predict(1e-3, v);
    alive = mh->correct(h, lm).hypotheses;
    (void)ukf->correct(h, lm);
  }
  std::printf("two modes: one UKF at %.4f, the multi-hypothesis start's best at %.4f (%d hypotheses alive)\n",
              ukf->mean()[0], mh->mean()[0], alive);
  EXPECT_NEAR(ukf->mean()[0], -0.5, 0.01);
  EXPECT_NEAR(mh->mean()[0], 0.5, 0.01);
  EXPECT_GE(alive, 1);
}

TEST(MakeEstimator, BuildsParticleMultiHypothesisAndHandOverChains) {
  EstimatorOptions o;
  o.particles = 50;
  o.hypotheses = 4;
  const auto x = Eigen::VectorXd::Zero(2);
  const auto P = Eigen::MatrixXd::Identity(2, 2);
  o.type = EstimatorOptions::Type::Particle;
  EXPECT_STREQ(makeEstimator(x, P, Eigen::VectorXd::Ones(2), Eigen::VectorXd::Zero(2), 1, o)->name(), "particle");
  o.type = EstimatorOptions::Type::MultiHypothesis;
  EXPECT_STREQ(makeEstimator(x, P, Eigen::VectorXd::Ones(2), Eigen::VectorXd::Zero(2), 1, o)->name(), "multi_hypothesis");
  o.hand_over = true;
  o.hand_over_to = EstimatorOptions::Type::Ukf;
  auto e = makeEstimator(x, P, Eigen::VectorXd::Ones(2), Eigen::VectorXd::Zero(2), 1, o);
  EXPECT_STREQ(e->name(), "multi_hypothesis+ukf");
  EXPECT_TRUE(e->mayEvaluateAwayFromMean());
  o.hand_over_to = EstimatorOptions::Type::Particle;
  EXPECT_THROW(makeEstimator(x, P, Eigen::VectorXd::Ones(2), Eigen::VectorXd::Zero(2), 1, o), std::invalid_argument);
}

// The filter's own cycle: predict (fading, process noise) and correct (tempering, resampling,
// the moves, a gated outlier and a lock-out) with 1000 particles.
TEST(ParticleFilter, PredictAndCorrectAllocateNothing) {
  EstimatorOptions o = particleOptions(1000, 3, 9);
  o.gate = 16;
  o.lockout = 5;
  ParticleFilter pf(Eigen::Vector2d(1.3, 0.1), Eigen::Vector2d(0.0025, 0.01).asDiagonal(), Eigen::Vector2d(1.1, 1.0),
                    Eigen::Vector2d(0.0, 0.001), 2, o);
  OneBeamBarrel h;  // reading 0; reading 1 below is an outlier of the same model until the lock-out
  LinearizedMeasurements lm;
  lm.resize(2, 2);
  lm.sigma << 5e-4, 5e-4;
  lm.valid.setOnes();
  int gated = 0, resampled = 0, lockouts = 0;
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(2);
  AllocationGuard guard;
  for (int k = 0; k < 200; ++k) {
    lm.z << 1.0724, 1.0724 + (k < 100 ? 0.01 : 0.0);
    pf.predict(1e-3, v);
    const EstimatorReport rep = pf.correct(h, lm);
    gated += rep.gated;
    resampled += rep.resampled;
    lockouts += rep.lockout_recoveries;
  }
  guard.release();
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_GT(gated, 0);
  EXPECT_GT(resampled, 0);
  EXPECT_GT(lockouts, 0);
  EXPECT_TRUE(pf.mean().allFinite());
}

/// Controller::step of a task file, 300 cycles after a first one, under the counting allocator.
void expectStepsAllocateNothing(const std::string& file, const char* name, double hand_over_after = 0) {
  TaskFile tf = loadTaskFile(sourceDir() + "/examples/" + file);
  if (hand_over_after > 0) tf.task.estimator.hand_over_after = hand_over_after;
  Controller c(tf.task);
  ASSERT_STREQ(c.estimator()->name(), name);
  Eigen::VectorXd q = tf.task.q0, qdot(q.size()), z(2);
  z << 0.31, 0.37;
  (void)c.step(0.0, q, z, qdot);
  AllocationGuard guard;
  for (int k = 1; k <= 300; ++k) {
    (void)c.step(k * 1e-3, q, z, qdot);
    q += 1e-3 * qdot;
  }
  guard.release();
  EXPECT_EQ(guard.count(), 0u) << file;
  EXPECT_TRUE(c.estimator()->mean().allFinite()) << file;
}

TEST(ParticleFilter, ControllerStepOfFig3AllocatesNothing) {
  expectStepsAllocateNothing("fig3_plane_barrel_particle.yaml", "particle");
}

// The hand-over within the 300 cycles (at 0.1 s), and the multi-hypothesis start's cycle.
TEST(HandOverEstimator, ControllerStepAcrossTheHandOverAllocatesNothing) {
  expectStepsAllocateNothing("fig3_plane_barrel_particle_ekf.yaml", "particle+ekf", 0.1);
  expectStepsAllocateNothing("fig3_plane_barrel_multi_hypothesis.yaml", "multi_hypothesis+ekf", 0.1);
}

// The particles' readings come from the ray cast alone (laserDistanceAt): equal, at seeded
// random chi_u over 3x fig3's prior, to the distance coordinate of the full closed-form
// closure from the mean's chi_f, and NaN exactly where that closure has no physical solution.
TEST(ParticleFilter, RayCastDistanceEqualsTheFullClosure) {
  TaskFile tf = loadTaskFile(sourceDir() + "/examples/fig3_plane_barrel_particle.yaml");
  const Task& t = tf.task;
  RobotData rd(t.robot);
  forwardKinematics(t.robot, t.q0, rd);
  std::mt19937 rng(21);
  std::normal_distribution<double> g(0, 1);
  const std::vector<int> est = t.estimatedIndices();
  int compared = 0, missed = 0;
  for (int k = 0; k < 2000; ++k) {
    Eigen::VectorXd chiu = t.uncertaintyValues();
    for (int i : est) chiu[i] += 3 * t.uncertainty[static_cast<std::size_t>(i)].sigma * g(rng);
    for (int f = 0; f < t.numFeatures(); ++f) {
      LoopData full(t, f), fast(t, f);
      const LoopStatus s = makeConsistent(t, f, rd, chiu, full);
      const double z = laserDistanceAt(t, f, rd, chiu, fast);
      if (closedPhysically(t.features[static_cast<std::size_t>(f)], s, full.chif)) {
        ASSERT_TRUE(std::isfinite(z)) << k << " " << f;
        EXPECT_NEAR(z, full.chif[5], 1e-12) << k << " " << f;
        ++compared;
      } else {
        EXPECT_FALSE(std::isfinite(z)) << k << " " << f;
        ++missed;
      }
    }
  }
  EXPECT_GT(compared, 1000);
  EXPECT_GT(missed, 10);
}

}  // namespace
}  // namespace itasc::test
