// The unscented Kalman filter (and the EKF through the same MeasurementFunction) against
// independent references: an exact Kalman filter on a linear Gaussian model, the closed-form
// moments of a quadratic measurement (and a Monte Carlo of them), its handling of sigma points
// without a model, the estimator factory, fig3 with type ukf, and the allocation-free cycle.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "alloc_counter.hpp"
#include "itasc/estimation/make_estimator.hpp"
#include "itasc/estimation/unscented_kalman_filter.hpp"
#include "itasc/io/task_file.hpp"
#include "itasc/runtime/controller.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

/// z = H x + c: linear, with its Jacobian (and zero Hessians for the EKF's second order).
class LinearFunction final : public MeasurementFunction {
 public:
  Eigen::MatrixXd H;
  Eigen::VectorXd c;
  int calls = 0;
  bool linearize(const Eigen::VectorXd& x, bool second_order, LinearizedMeasurements& out) override {
    ++calls;
    out.zhat.noalias() = H * x;
    out.zhat += c;
    out.H = H;
    if (second_order) out.hessian.setZero();
    return true;
  }
};

/// z = x^T A x + b^T x (one reading, A symmetric).
class QuadraticFunction final : public MeasurementFunction {
 public:
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  bool linearize(const Eigen::VectorXd& x, bool, LinearizedMeasurements& out) override {
    out.zhat[0] = x.dot(A * x) + b.dot(x);
    out.H.row(0) = (2.0 * A * x + b).transpose();
    return true;
  }
};

EstimatorOptions noGate(EstimatorOptions::Type type) {
  EstimatorOptions o;
  o.type = type;
  o.gate = 1e300;
  return o;
}

// A linear Gaussian model with process noise (random walk and known velocity), fading on one
// state and 1 or 2 readings per step whose rows turn with time, 400 steps of 10 ms. The EKF
// (sequential scalar updates, Joseph form) and the UKF (sigma points, joint update), both
// through a MeasurementFunction, against the exact Kalman filter written here in its
// textbook batch form: x- = x + v dt, P- = Lambda P Lambda + Q dt, K = P- H^T (H P- H^T + R)^-1,
// x+ = x- + K (z - H x- - c), P+ = (I - K H) P-. To 1e-10 at every step.
TEST(UnscentedKalmanFilter, EqualsTheExactKalmanFilterOnALinearGaussianModel) {
  const int n = 3, steps = 400;
  const double dt = 0.01;
  const Eigen::Vector3d q(0.3, 0.0, 0.1), vel(0.1, 0.0, -0.05), fading(1.0, 1.2, 1.0);
  Eigen::Vector3d x0(0.5, -0.2, 0.1);
  Eigen::Matrix3d P0;
  P0 << 0.04, 0.01, 0.0, 0.01, 0.09, -0.02, 0.0, -0.02, 0.05;
  for (auto type : {EstimatorOptions::Type::Ekf, EstimatorOptions::Type::Ukf}) {
    std::mt19937 rng(7);
    std::normal_distribution<double> g(0, 1);
    auto filter = makeEstimator(x0, P0, fading, q, 2, noGate(type));
    Eigen::VectorXd x = x0;
    Eigen::MatrixXd P = P0;
    Eigen::Vector3d truth(0.55, -0.25, 0.12);
    double worst = 0;
    for (int k = 1; k <= steps; ++k) {
      for (int i = 0; i < n; ++i) truth[i] += vel[i] * dt + q[i] * std::sqrt(dt) * g(rng);
      const int m = 1 + k % 2;
      LinearFunction h;
      h.H.resize(m, n);
      h.c.resize(m);
      LinearizedMeasurements lm;
      lm.resize(m, n);
      for (int j = 0; j < m; ++j) {
        const double a = 0.013 * k + 1.7 * j;
        h.H.row(j) << std::cos(a), 0.5 * std::sin(a) + 0.2, 0.3 * std::cos(2 * a);
        h.c[j] = 0.4 * j;
        lm.sigma[j] = 0.05 + 0.05 * j;
        lm.z[j] = h.H.row(j).dot(truth) + h.c[j] + lm.sigma[j] * g(rng);
      }
      lm.valid.setOnes();
      // Reference.
      x += vel * dt;
      const Eigen::Vector3d lam = fading.array().pow(dt).sqrt();  // fading_period 1 s
      P = (lam.asDiagonal() * P * lam.asDiagonal()).eval();
      P += Eigen::Matrix3d(q.cwiseAbs2().asDiagonal()) * dt;
      const Eigen::MatrixXd R = lm.sigma.cwiseAbs2().asDiagonal();
      const Eigen::MatrixXd K = P * h.H.transpose() * (h.H * P * h.H.transpose() + R).inverse();
      x += K * (lm.z - h.H * x - h.c);
      P = (Eigen::Matrix3d::Identity() - K * h.H) * P;
      P = 0.5 * (P + P.transpose()).eval();
      // The filter under test.
      filter->predict(dt, vel);
      const EstimatorReport rep = filter->correct(h, lm);
      ASSERT_EQ(rep.used, m) << filter->name() << " step " << k;
      ASSERT_TRUE(matrixNear(filter->mean(), x, 1e-10)) << filter->name() << " mean, step " << k;
      ASSERT_TRUE(matrixNear(filter->covariance(), P, 1e-10)) << filter->name() << " covariance, step " << k;
      worst = std::max({worst, (filter->mean() - x).cwiseAbs().maxCoeff(), (filter->covariance() - P).cwiseAbs().maxCoeff()});
    }
    std::printf("%s on the linear model, %d steps: max difference to the exact Kalman filter %.2g\n", filter->name(),
                steps, worst);
  }
}

// One scalar state x ~ N(mu, s^2), z = a x^2 + b x: E z = a (mu^2 + s^2) + b mu,
// var z = 2 a^2 s^4 + (2 a mu + b)^2 s^2, cov(x, z) = s^2 (2 a mu + b). With the default
// weights (alpha 1, beta 2, kappa 0) the unscented transform gives all three exactly in one
// dimension, so the update is the linear MMSE estimate built from the exact moments:
// x+ = mu + cov / (var + r) nu, P+ = s^2 - cov^2 / (var + r).
TEST(UnscentedKalmanFilter, QuadraticReadingInOneDimensionHasTheExactMoments) {
  const double mu = 0.7, s = 0.3, a = 2.0, b = -0.5, sigma = 0.05, z = 1.4;
  QuadraticFunction h;
  h.A = Eigen::MatrixXd::Constant(1, 1, a);
  h.b = Eigen::VectorXd::Constant(1, b);
  UnscentedKalmanFilter ukf(Eigen::VectorXd::Constant(1, mu), Eigen::MatrixXd::Constant(1, 1, s * s),
                            Eigen::VectorXd::Ones(1), Eigen::VectorXd::Zero(1), 1, noGate(EstimatorOptions::Type::Ukf));
  LinearizedMeasurements lm;
  lm.resize(1, 1);
  lm.z[0] = z;
  lm.sigma[0] = sigma;
  lm.valid.setOnes();
  ASSERT_EQ(ukf.correct(h, lm).used, 1);
  const double ez = a * (mu * mu + s * s) + b * mu;
  const double vz = 2 * a * a * std::pow(s, 4) + std::pow(2 * a * mu + b, 2) * s * s;
  const double cxz = s * s * (2 * a * mu + b);
  EXPECT_NEAR(ukf.predictedReadings()[0], ez, 1e-14);
  EXPECT_NEAR(ukf.innovationCovariance()(0, 0), vz + sigma * sigma, 1e-14);
  EXPECT_NEAR(ukf.crossCovariance()(0, 0), cxz, 1e-14);
  EXPECT_NEAR(ukf.mean()[0], mu + cxz / (vz + sigma * sigma) * (z - ez), 1e-14);
  EXPECT_NEAR(ukf.covariance()(0, 0), s * s - cxz * cxz / (vz + sigma * sigma), 1e-14);
  // The EKF's first-order prediction misses the curvature: its predicted reading is h(mu).
  EXPECT_GT(std::abs(ez - (a * mu * mu + b * mu)), 0.1);
}

// Three states, z = x^T A x + b^T x with x ~ N(mu, P): E z = mu^T A mu + tr(A P) + b^T mu and
// cov(x, z) = P (2 A mu + b) (third central moments vanish), which the transform gives exactly
// in any dimension; the closed forms are checked by a Monte Carlo of 400000 samples (seed 3),
// each within 5 of its standard errors. The variance is not exact in n dimensions: with
// M = L^T A L (P = L L^T) the transform gives g^T P g + n sum M_ii^2 + (tr M)^2, against
// the true g^T P g + 2 sum_ij M_ij^2 (g = 2 A mu + b), as docs/estimation.md states.
TEST(UnscentedKalmanFilter, QuadraticReadingInThreeDimensionsMeanAndCrossCovarianceExact) {
  const int n = 3;
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  Eigen::MatrixXd B = gaussianMatrix(n, n, rng), A = 0.5 * (B + B.transpose());
  const Eigen::Vector3d mu(0.2, -0.4, 0.9), b(0.3, 0.1, -0.7);
  Eigen::MatrixXd G = gaussianMatrix(n, n, rng);
  const Eigen::MatrixXd P = 0.05 * (G * G.transpose() + 0.2 * Eigen::MatrixXd::Identity(n, n));
  QuadraticFunction h;
  h.A = A;
  h.b = b;
  UnscentedKalmanFilter ukf(mu, P, Eigen::VectorXd::Ones(n), Eigen::VectorXd::Zero(n), 1, noGate(EstimatorOptions::Type::Ukf));
  LinearizedMeasurements lm;
  lm.resize(1, n);
  lm.z[0] = 0.0;
  lm.sigma[0] = 0.1;
  lm.valid.setOnes();
  ASSERT_EQ(ukf.correct(h, lm).used, 1);
  const double ez = mu.dot(A * mu) + (A * P).trace() + b.dot(mu);
  const Eigen::Vector3d gz = 2 * A * mu + b;
  const Eigen::Vector3d cxz = P * gz;
  EXPECT_NEAR(ukf.predictedReadings()[0], ez, 1e-13);
  EXPECT_TRUE(matrixNear(ukf.crossCovariance().col(0), cxz, 1e-13));
  const Eigen::MatrixXd L = P.llt().matrixL();
  const Eigen::MatrixXd M = L.transpose() * A * L;
  const double ut_var = gz.dot(P * gz) + n * M.diagonal().squaredNorm() + M.trace() * M.trace();
  const double true_var = gz.dot(P * gz) + 2 * M.squaredNorm();
  EXPECT_NEAR(ukf.innovationCovariance()(0, 0), ut_var + 0.01, 1e-13);
  // The closed forms themselves, by Monte Carlo.
  const int N = 400000;
  double sz = 0, sz2 = 0;
  Eigen::Vector3d sx = Eigen::Vector3d::Zero(), sxz = Eigen::Vector3d::Zero();
  for (int i = 0; i < N; ++i) {
    const Eigen::Vector3d x = mu + L * Eigen::Vector3d(g(rng), g(rng), g(rng));
    const double zi = x.dot(A * x) + b.dot(x);
    sz += zi;
    sz2 += zi * zi;
    sx += x;
    sxz += x * zi;
  }
  const double mz = sz / N, vz = sz2 / N - mz * mz;
  const Eigen::Vector3d cov = sxz / N - (sx / N) * mz;
  EXPECT_NEAR(mz, ez, 5 * std::sqrt(true_var / N));
  EXPECT_NEAR(vz, true_var, 5 * true_var * std::sqrt(10.0 / N));  // kurtosis of a quadratic form below 10
  for (int i = 0; i < n; ++i) EXPECT_NEAR(cov[i], cxz[i], 5 * std::sqrt(P(i, i) * true_var * 3 / N)) << i;
  std::printf("quadratic, 3 states: E z %.6f (Monte Carlo %.6f), var z true %.5f (Monte Carlo %.5f), unscented %.5f\n",
              ez, mz, true_var, vz, ut_var);
}

/// A reading of x0 that has no value where |x - x_mean| > reach in some coordinate (a loop
/// that does not close away from the mean).
class ReachLimitedFunction final : public MeasurementFunction {
 public:
  Eigen::VectorXd centre;
  double reach = 1.0;
  int calls = 0;
  bool linearize(const Eigen::VectorXd& x, bool, LinearizedMeasurements& out) override {
    ++calls;
    if ((x - centre).cwiseAbs().maxCoeff() > reach) return false;
    out.zhat[0] = x[0];
    out.H.setZero();
    out.H(0, 0) = 1.0;
    return true;
  }
};

// Sigma points at sqrt(2) sigma = 1.41 (P = I, n = 2): with a reach of 1 the set is redone at
// alpha 1/2 (points at 0.71), and the update is the exact one of the linear reading
// (it is linear where it has a value); with a reach of 0.1 no set within 3 retries (0.18 at
// alpha 1/8; ukf_retries set to 3) has a value: the update is skipped and the estimate kept.
TEST(UnscentedKalmanFilter, SigmaPointWithoutAModelShrinksTheSpreadOrSkipsTheUpdate) {
  const Eigen::Vector2d x0(0.1, -0.3);
  EstimatorOptions three;
  three.ukf_retries = 3;
  LinearizedMeasurements lm;
  lm.resize(1, 2);
  lm.z[0] = 0.5;
  lm.sigma[0] = 1.0;
  lm.valid.setOnes();
  {
    UnscentedKalmanFilter ukf(x0, Eigen::Matrix2d::Identity(), Eigen::VectorXd::Ones(2), Eigen::VectorXd::Zero(2), 1,
                              three);
    ReachLimitedFunction h;
    h.centre = x0;
    const EstimatorReport rep = ukf.correct(h, lm);
    EXPECT_EQ(rep.used, 1);
    EXPECT_EQ(rep.spread_reductions, 1);
    EXPECT_FALSE(rep.sigma_points_failed);
    EXPECT_NEAR(ukf.mean()[0], x0[0] + 0.5 * (0.5 - x0[0]), 1e-14);  // K = 1 / (1 + 1)
    EXPECT_NEAR(ukf.covariance()(0, 0), 0.5, 1e-14);
    EXPECT_EQ(lm.zhat[0], x0[0]) << "m holds the prediction at the mean";
  }
  {
    UnscentedKalmanFilter ukf(x0, Eigen::Matrix2d::Identity(), Eigen::VectorXd::Ones(2), Eigen::VectorXd::Zero(2), 1,
                              three);
    ReachLimitedFunction h;
    h.centre = x0;
    h.reach = 0.1;
    const EstimatorReport rep = ukf.correct(h, lm);
    EXPECT_EQ(rep.used, 0);
    EXPECT_EQ(rep.skipped, 1);
    EXPECT_EQ(rep.spread_reductions, 3);
    EXPECT_TRUE(rep.sigma_points_failed);
    EXPECT_EQ(ukf.mean(), Eigen::VectorXd(x0));
    EXPECT_EQ(ukf.covariance(), Eigen::MatrixXd(Eigen::Matrix2d::Identity()));
    EXPECT_EQ(h.calls, 1 + 4 * 1);  // the mean, then each of 4 sets fails at its first point
  }
}

/// Two readings x0 and x1; the second has no value (NaN) away from the mean in x1 (its loop has
/// no solution there, as the estimation stage reports it).
class HalfLimitedFunction final : public MeasurementFunction {
 public:
  Eigen::VectorXd centre;
  bool linearize(const Eigen::VectorXd& x, bool, LinearizedMeasurements& out) override {
    out.zhat[0] = x[0];
    out.zhat[1] = std::abs(x[1] - centre[1]) > 1e-3 ? std::nan("") : x[1];
    out.H.setIdentity();
    return true;
  }
};

// After the retries, the reading without a value is left out and the other updates exactly.
TEST(UnscentedKalmanFilter, ReadingWithoutAValueAtSomePointIsLeftOutAndTheOthersUpdate) {
  const Eigen::Vector2d x0(0.1, -0.3);
  EstimatorOptions o = noGate(EstimatorOptions::Type::Ukf);
  o.ukf_retries = 3;
  UnscentedKalmanFilter ukf(x0, Eigen::Matrix2d::Identity(), Eigen::VectorXd::Ones(2), Eigen::VectorXd::Zero(2), 2, o);
  HalfLimitedFunction h;
  h.centre = x0;
  LinearizedMeasurements lm;
  lm.resize(2, 2);
  lm.z << 0.5, 0.0;
  lm.sigma << 1.0, 1.0;
  lm.valid.setOnes();
  const EstimatorReport rep = ukf.correct(h, lm);
  EXPECT_EQ(rep.used, 1);
  EXPECT_EQ(rep.skipped, 1);
  EXPECT_EQ(rep.spread_reductions, 3);
  EXPECT_FALSE(rep.sigma_points_failed);
  EXPECT_NEAR(ukf.mean()[0], x0[0] + 0.5 * (0.5 - x0[0]), 1e-14);
  EXPECT_EQ(ukf.mean()[1], x0[1]);
  EXPECT_NEAR(ukf.covariance()(0, 0), 0.5, 1e-14);
  EXPECT_EQ(ukf.covariance()(1, 1), 1.0);
}

// The gate per scalar reading: an outlier is gated, the estimate kept, the other reading used.
TEST(UnscentedKalmanFilter, GateRejectsAnOutlierAndUsesTheOtherReading) {
  LinearFunction h;
  h.H = Eigen::Matrix2d::Identity();
  h.c = Eigen::Vector2d::Zero();
  UnscentedKalmanFilter ukf(Eigen::VectorXd::Zero(2), Eigen::Matrix2d::Identity() * 1e-4, Eigen::VectorXd::Ones(2),
                            Eigen::VectorXd::Zero(2), 2, EstimatorOptions{});
  LinearizedMeasurements lm;
  lm.resize(2, 2);
  lm.z << 1.0, 0.001;  // 100 sigma of the prior; 0.1 sigma
  lm.sigma << 1e-3, 1e-3;
  lm.valid.setOnes();
  const EstimatorReport rep = ukf.correct(h, lm);
  EXPECT_EQ(rep.gated, 1);
  EXPECT_EQ(rep.used, 1);
  EXPECT_EQ(ukf.mean()[0], 0.0);
  EXPECT_NEAR(ukf.mean()[1], 0.001 * 1e-4 / (1e-4 + 1e-6), 1e-15);
}

TEST(UnscentedKalmanFilter, BadOptionsThrowAndRestartChecks) {
  EstimatorOptions o;
  o.ukf_alpha = 0.0;
  EXPECT_THROW(UnscentedKalmanFilter(Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1), Eigen::VectorXd::Ones(1),
                                     Eigen::VectorXd::Zero(1), 1, o),
               std::invalid_argument);
  UnscentedKalmanFilter ukf(Eigen::VectorXd::Zero(2), Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Ones(2),
                            Eigen::VectorXd::Zero(2), 1, EstimatorOptions{});
  Eigen::Matrix2d C;
  C << 1, 2, 2, 1;  // not positive definite
  EXPECT_FALSE(ukf.restart(Eigen::VectorXd::Ones(2), C));
  EXPECT_EQ(ukf.mean(), Eigen::VectorXd::Zero(2));
  EXPECT_EQ(ukf.covariance(), Eigen::MatrixXd(Eigen::Matrix2d::Identity()));
  C << 2, 0.5, 0.3, 1;
  ASSERT_TRUE(ukf.restart(Eigen::VectorXd::Ones(2), C));
  EXPECT_EQ(ukf.covariance()(0, 1), 0.4);
  EXPECT_EQ(ukf.covariance()(1, 0), 0.4);
}

TEST(MakeEstimator, BuildsTheTypeTheOptionsName) {
  EstimatorOptions o;
  auto e = makeEstimator(Eigen::VectorXd::Zero(2), Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Ones(2),
                         Eigen::VectorXd::Zero(2), 1, o);
  EXPECT_STREQ(e->name(), "ekf");
  EXPECT_NE(dynamic_cast<ExtendedKalmanFilter*>(e.get()), nullptr);
  o.type = EstimatorOptions::Type::Ukf;
  e = makeEstimator(Eigen::VectorXd::Zero(2), Eigen::MatrixXd::Identity(2, 2), Eigen::VectorXd::Ones(2),
                    Eigen::VectorXd::Zero(2), 1, o);
  EXPECT_STREQ(e->name(), "ukf");
  EXPECT_NE(dynamic_cast<UnscentedKalmanFilter*>(e.get()), nullptr);
}

// The filter's own cycle (predict with fading and process noise, a correct with a lock-out
// recovery and gating along the way) and the whole Controller::step of fig3 with type ukf.
TEST(UnscentedKalmanFilter, PredictAndCorrectAllocateNothing) {
  const int n = 5;
  std::mt19937 rng(5);
  Eigen::MatrixXd G = gaussianMatrix(n, n, rng);
  EstimatorOptions o;
  o.lockout = 7;
  UnscentedKalmanFilter ukf(Eigen::VectorXd::Zero(n), G * G.transpose() + Eigen::MatrixXd::Identity(n, n) * 1e-2,
                            Eigen::VectorXd::Constant(n, 1.1), Eigen::VectorXd::Constant(n, 1e-3), 2, o);
  LinearFunction h;
  h.H = gaussianMatrix(2, n, rng);
  h.c = Eigen::Vector2d::Zero();
  LinearizedMeasurements lm;
  lm.resize(2, n);
  lm.z << 0.01, 50.0;  // the second is an outlier until the lock-out takes it
  lm.sigma << 1e-3, 1e-3;
  lm.valid.setOnes();
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(n);
  int gated = 0, recovered = 0;
  AllocationGuard guard;
  for (int k = 0; k < 300; ++k) {
    ukf.predict(1e-3, v);
    const EstimatorReport rep = ukf.correct(h, lm);
    gated += rep.gated;
    recovered += rep.lockout_recoveries;
  }
  guard.release();
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_GT(gated, 0);
  EXPECT_GT(recovered, 0);
}

TEST(UnscentedKalmanFilter, ControllerStepOfFig3AllocatesNothing) {
  TaskFile tf = loadTaskFile(sourceDir() + "/examples/fig3_plane_barrel_ukf.yaml");
  ASSERT_EQ(tf.task.estimator.type, EstimatorOptions::Type::Ukf);
  Controller c(tf.task);
  ASSERT_STREQ(c.estimator()->name(), "ukf");
  Eigen::VectorXd q = tf.task.q0, qdot(q.size()), z(2);
  z << 0.31, 0.37;
  (void)c.step(0.0, q, z, qdot);
  AllocationGuard guard;
  for (int k = 1; k <= 300; ++k) {
    (void)c.step(k * 1e-3, q, z, qdot);
    q += 1e-3 * qdot;
  }
  guard.release();
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_TRUE(c.estimator()->mean().allFinite());
}

}  // namespace
}  // namespace itasc::test
