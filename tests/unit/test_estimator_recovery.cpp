// Recovering the estimator: the gate lock-out recovery of ExtendedKalmanFilter
// (EstimatorOptions::lockout, EstimatorReport::lockout_recoveries) and
// Controller::resetEstimate, each against a reference computed here.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "independent_closure.hpp"
#include "itasc/estimation/estimator.hpp"
#include "itasc/runtime/controller.hpp"
#include "task_fixtures.hpp"

namespace itasc::test {
namespace {

LinearizedMeasurements scalarReading(double z, double zhat, double sigma) {
  LinearizedMeasurements m;
  m.resize(1, 1);
  m.H(0, 0) = 1.0;
  m.z[0] = z;
  m.zhat[0] = zhat;
  m.sigma[0] = sigma;
  m.valid.setOnes();
  return m;
}

// The scenario of the lock-out tests: an overconfident scalar filter (sigma 1e-5 around 0) reads
// the truth 0 for 50 readings, then the truth jumps to 0.05 = 50 reading sigmas (reading sigma
// 1e-3, H = 1, seed 21). Lockout L = 10, gate 16.
struct LockoutScenario {
  static constexpr double sigma = 1e-3, r = sigma * sigma, P0 = 1e-10, jump = 0.05;
  EstimatorOptions o;
  std::mt19937 rng{21};
  std::normal_distribution<double> g{0, sigma};
  ExtendedKalmanFilter ekf;
  LockoutScenario()
      : o(options()),
        ekf(Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Constant(1, 1, P0), Eigen::VectorXd::Ones(1),
            Eigen::VectorXd::Zero(1), 1, o) {}
  static EstimatorOptions options() {
    EstimatorOptions o;
    o.gate = 16.0;
    o.lockout = 10;
    return o;
  }
  EstimatorReport read(double truth) { return ekf.correct(scalarReading(truth + g(rng), ekf.mean()[0], sigma)); }
  // Readings before the jump, then the first L - 1 after it: each of those gated, the state
  // untouched, no recovery.
  void upToTheLockout() {
    int before_recoveries = 0;
    for (int k = 0; k < 50; ++k) before_recoveries += read(0.0).lockout_recoveries;
    ASSERT_EQ(before_recoveries, 0);
    const double x = ekf.mean()[0], P = ekf.covariance()(0, 0);
    for (int j = 1; j < o.lockout; ++j) {
      const EstimatorReport rep = read(jump);
      ASSERT_EQ(rep.gated, 1) << "reading " << j << " after the jump";
      ASSERT_EQ(rep.lockout_recoveries, 0) << "reading " << j << " after the jump: too early";
      ASSERT_EQ(ekf.mean()[0], x);
      ASSERT_EQ(ekf.covariance()(0, 0), P);
    }
  }
};

// Readings 1 .. L-1 after the jump are gated (mean and covariance unchanged, no recovery); the
// L-th consecutive reading outside the gate is the lock-out: lockout_recoveries = 1, the reading
// is used. The estimate then converges to the new truth: after 300 more readings within
// 3 posterior sigmas of it, with the posterior sigma of at least ~100 readings.
TEST(GateLockout, RecoveryComesAtTheLockoutthGatedReadingAndTheEstimateConverges) {
  LockoutScenario sc;
  sc.upToTheLockout();
  if (HasFatalFailure()) return;
  const double x = sc.ekf.mean()[0], P = sc.ekf.covariance()(0, 0);
  const EstimatorReport rep = sc.read(sc.jump);
  EXPECT_EQ(rep.lockout_recoveries, 1) << "the L-th consecutive reading outside the gate (L = " << sc.o.lockout << ")";
  EXPECT_EQ(rep.gated, 0);
  EXPECT_EQ(rep.used, 1);
  EXPECT_GT(sc.ekf.covariance()(0, 0), P) << "P inflated";
  EXPECT_GT(sc.ekf.mean()[0], x) << "towards the new truth";
  int recoveries = rep.lockout_recoveries, gated = 0;
  for (int k = 0; k < 300; ++k) {
    const EstimatorReport rk = sc.read(sc.jump);
    recoveries += rk.lockout_recoveries;
    gated += rk.gated;
  }
  const double err = sc.ekf.mean()[0] - sc.jump, sd = std::sqrt(sc.ekf.covariance()(0, 0));
  std::printf("lock-out: 300 readings after the first recovery: error %.3g, sigma %.3g (%d gated, %d recoveries in all)\n",
              err, sd, gated, recoveries);
  EXPECT_LT(std::abs(err), 3 * sd) << "converged to the new truth within 3 sigma";
  EXPECT_LT(sd, 3 * sc.sigma / std::sqrt(100.0)) << "with the information of at least ~100 readings";
}

// The recovered reading lies on the gate (EstimatorOptions::lockout, docs/design.md item 8,
// docs/estimation.md): P is inflated by kappa such that nu^2 / S' = gate, S' = kappa H P H^T + r.
// Checked twice: the report's NIS of that reading, and nu^2 / S' with kappa recovered from the
// step of the mean, x+ - x = kappa P nu / (kappa P + r), independently of the report; the
// posterior variance is that of the inflated prior, kappa P r / S'. A reading put on the gate is
// then used with gain 1 - gate r / nu^2: the filter lands near the new truth and takes the
// next readings inside the gate, with no further recovery.
// Fails on the code as of 70fccef: it inflates by kappa = (nu^2 / S) / gate, which puts the
// reading on the gate only where H P H^T >> r. Here (P = 1e-10 << r = 1e-6, the overconfident
// case the recovery is for) kappa = 152 instead of 1.5e6, the recovered reading's NIS is 2391,
// not 16, and two more lock-outs (18 more gated readings) follow before the filter converges.
TEST(GateLockout, TheRecoveredReadingLiesOnTheGate) {
  LockoutScenario sc;
  sc.upToTheLockout();
  if (HasFatalFailure()) return;
  const double x = sc.ekf.mean()[0], P = sc.ekf.covariance()(0, 0), r = sc.r, gate = sc.o.gate;
  const double z = sc.jump + sc.g(sc.rng);
  const double nu = z - x;
  ASSERT_GT(nu * nu / (P + r), gate) << "the reading is outside the gate";
  const EstimatorReport rep = sc.ekf.correct(scalarReading(z, x, sc.sigma));
  ASSERT_EQ(rep.lockout_recoveries, 1);
  const double dx = sc.ekf.mean()[0] - x;
  const double kappa = dx * r / (P * (nu - dx));  // from dx (kappa P + r) = kappa P nu
  const double S_after = kappa * P + r;
  const double kappa_on_gate = (nu * nu / gate - r) / P;
  std::printf("lock-out: nu^2/S before %.4g; kappa from the mean's step %.6g, kappa that puts the reading on the gate %.6g; "
              "NIS reported %.6g, nu^2/S' %.6g (gate %.3g)\n",
              nu * nu / (P + r), kappa, kappa_on_gate, rep.nis, nu * nu / S_after, gate);
  EXPECT_NEAR(rep.nis, gate, 1e-9 * gate) << "the recovered reading's nu^2 / S' (reported NIS)";
  EXPECT_NEAR(nu * nu / S_after, gate, 1e-6 * gate) << "nu^2 / S' with kappa recovered from the mean's step";
  EXPECT_NEAR(sc.ekf.covariance()(0, 0), kappa * P * r / S_after, 1e-9 * sc.ekf.covariance()(0, 0))
      << "the posterior of the inflated prior";
  int recoveries = 0, gated = 0;
  for (int k = 0; k < 300; ++k) {
    const EstimatorReport rk = sc.read(sc.jump);
    recoveries += rk.lockout_recoveries;
    gated += rk.gated;
  }
  EXPECT_EQ(recoveries, 0) << "one recovery onto the gate is enough";
  EXPECT_EQ(gated, 0) << "after a recovery onto the gate the readings are inside it";
}

// ---------------------------------------------------------------------------------------
// Controller::resetEstimate
// ---------------------------------------------------------------------------------------

// fig3 without fading (five estimated coordinates, start-up batch), run for 50 cycles on
// readings of the true world (computed here by the independent closure at the true chi_u),
// then reset:
//  * to a feasible mean (the truth plus 1 mm / 0.1 deg) with a full covariance (random SPD,
//    seed 31): returns true; the estimator's mean and covariance are exactly those given, the
//    model's chi_u too; every loop is closed at the new chi_u: chi_f equals the loops closed
//    here by Gauss-Newton from the features' initial guesses at (q, new chi_u), to 1e-9; the
//    next 200 cycles run (no failure, both readings used) and the estimate stays within
//    4 sigma of the truth;
//  * to an infeasible mean, the barrel's axis through laser b (the laser inside the barrel):
//    returns false; a further reset to the feasible mean returns true again.
TEST(ResetEstimate, FeasibleResetClosesEveryLoopAndInfeasibleOneIsRefused) {
  TaskFile tf = loadTaskFile(sourceDir() + "/examples/fig3_plane_barrel_no_fading.yaml");
  const Task& task = tf.task;
  Controller c(task);
  const std::vector<int> est = c.estimatedIndices();
  const int ne = static_cast<int>(est.size()), n = task.numJoints();
  ASSERT_EQ(ne, 5);
  const Eigen::VectorXd truth = task.trueUncertaintyValues();
  IndependentClosure world(task);
  Eigen::VectorXd q = task.q0, qdot(n), z(2);
  std::mt19937 rng(31);
  std::normal_distribution<double> g(0, 1);
  auto readings = [&](const Eigen::VectorXd& at) {
    EXPECT_TRUE(world.close(at, truth));
    for (int j = 0; j < 2; ++j) {
      const Measurement& m = task.measurements[static_cast<std::size_t>(j)];
      z[j] = world.chif(m.feature)[m.coordinate] + m.sigma * g(rng);
    }
  };
  double t = 0;
  const double dt = 1e-3;
  Eigen::VectorXd q_last = q;  // the q of the controller's last cycle: resetEstimate closes the loops there
  for (int k = 0; k < 50; ++k, t += dt) {
    readings(q);
    ASSERT_NE(c.step(t, q, z, qdot).health, CycleHealth::Failed);
    q_last = q;
    q += dt * qdot;
  }

  Eigen::VectorXd mean(ne);
  Eigen::VectorXd sd(ne);
  for (int k = 0; k < ne; ++k) {
    const UncertaintyCoordinate& u = task.uncertainty[static_cast<std::size_t>(est[static_cast<std::size_t>(k)])];
    const bool angle = u.name.rfind("alpha", 0) == 0 || u.name.rfind("beta", 0) == 0;
    mean[k] = truth[est[static_cast<std::size_t>(k)]] + (angle ? 0.1 * M_PI / 180 : 1e-3);
    sd[k] = angle ? 0.2 * M_PI / 180 : 2e-3;
  }
  Eigen::MatrixXd L = Eigen::MatrixXd::Identity(ne, ne);
  for (int i = 0; i < ne; ++i)
    for (int j = 0; j < i; ++j) L(i, j) = 0.3 * g(rng);
  Eigen::MatrixXd C = L * L.transpose();
  const Eigen::VectorXd d = C.diagonal().cwiseSqrt().cwiseInverse();
  C = (d.asDiagonal() * C * d.asDiagonal()).eval();  // a correlation matrix
  Eigen::MatrixXd cov = sd.asDiagonal() * C * sd.asDiagonal();
  cov = (0.5 * (cov + cov.transpose())).eval();  // exactly symmetric: the filter keeps the symmetric part

  ASSERT_TRUE(c.resetEstimate(mean, cov)) << "a feasible mean";
  EXPECT_TRUE(matrixNear(c.estimator()->mean(), mean, 0.0));
  EXPECT_TRUE(matrixNear(c.estimator()->covariance(), cov, 0.0));
  for (int k = 0; k < ne; ++k) EXPECT_EQ(c.chiu()[est[static_cast<std::size_t>(k)]], mean[k]) << "chi_u of state " << k;
  Eigen::VectorXd chiu_new = task.uncertaintyValues();
  for (int k = 0; k < ne; ++k) chiu_new[est[static_cast<std::size_t>(k)]] = mean[k];
  IndependentClosure ref(task);  // from the features' initial guesses
  ASSERT_TRUE(ref.close(q_last, chiu_new));
  double worst_chif = 0;
  for (int f = 0; f < task.numFeatures(); ++f) {
    worst_chif = std::max(worst_chif, (c.chif(f) - ref.chif(f)).cwiseAbs().maxCoeff());
    EXPECT_TRUE(matrixNear(c.chif(f), ref.chif(f), 1e-9)) << "feature " << task.features[static_cast<std::size_t>(f)].name;
  }
  std::printf("reset: max |chi_f - chi_f(Gauss-Newton)| %.2g\n", worst_chif);

  int used = 0, cycles = 0;
  for (int k = 0; k < 200; ++k, t += dt, ++cycles) {
    readings(q);
    const CycleStatus st = c.step(t, q, z, qdot);
    ASSERT_NE(st.health, CycleHealth::Failed) << "cycle " << k << " after the reset";
    used += st.estimator.used;
    q_last = q;
    q += dt * qdot;
  }
  EXPECT_EQ(used, 2 * cycles) << "every reading used after the reset";
  for (int k = 0; k < ne; ++k) {
    const double e = c.estimator()->mean()[k] - truth[est[static_cast<std::size_t>(k)]];
    const double s = std::sqrt(c.estimator()->covariance()(k, k));
    EXPECT_LT(std::abs(e), 4 * s) << "state " << k << ": error " << e << ", sigma " << s;
  }

  // Infeasible: the barrel's axis through laser b's origin (robot side, at the current q).
  const int fb = task.featureIndex("b");
  ASSERT_TRUE(world.close(q_last, truth));
  const Eigen::Vector3d laser = world.loop(fb).X_W_O2.p;
  Eigen::VectorXd bad = c.estimator()->mean();
  for (int k = 0; k < ne; ++k) {
    const std::string& name = task.uncertainty[static_cast<std::size_t>(est[static_cast<std::size_t>(k)])].name;
    if (name == "xu_b") bad[k] = laser.x();
    if (name == "yu_b") bad[k] = laser.y();
  }
  // A refused reset leaves the state as it was: estimate, chi_u, chi_f, and the next cycle runs.
  const Eigen::VectorXd mean_before = c.estimator()->mean(), chiu_before = c.chiu();
  const Eigen::MatrixXd cov_before = c.estimator()->covariance();
  std::vector<Vector6> chif_before;
  for (int f = 0; f < task.numFeatures(); ++f) chif_before.push_back(c.chif(f));
  EXPECT_FALSE(c.resetEstimate(bad, cov)) << "laser b inside the barrel: no physical solution";
  EXPECT_EQ(c.estimator()->mean(), mean_before);
  EXPECT_EQ(c.estimator()->covariance(), cov_before);
  EXPECT_EQ(c.chiu(), chiu_before);
  for (int f = 0; f < task.numFeatures(); ++f)
    EXPECT_TRUE(matrixNear(c.chif(f), chif_before[static_cast<std::size_t>(f)], 1e-12)) << "feature " << f;
  readings(q);
  EXPECT_NE(c.step(t, q, z, qdot).health, CycleHealth::Failed) << "the cycle after a refused reset";
  EXPECT_TRUE(c.resetEstimate(mean, cov)) << "and back to a feasible estimate";
}

}  // namespace
}  // namespace itasc::test

namespace itasc::test {
namespace {

// The monitor's gating test: a window whose readings are more than a tenth gated (and at least
// 20) is a detection, with the cause "gating"; a consistent window is not; after a detection
// it waits a whole window.
TEST(DivergenceMonitor, AWindowMostlyGatedIsADetection) {
  const int W = 100;
  DivergenceMonitor m(W, 1e-6);
  // Two readings per cycle, used, each with NIS 1 (the chi^2(1) mean): consistent.
  for (int i = 0; i < 5 * W; ++i) ASSERT_EQ(m.update(2.0, 2, 0, 0, false), DivergenceCause::None) << i;
  // One of the two gated from now on (a wrong plane beside a right barrel): detected once the
  // window holds 20 gated readings and they exceed a tenth of its readings.
  int at = -1;
  for (int i = 0; i < W && at < 0; ++i)
    if (m.update(1.0, 1, 1, 0, false) == DivergenceCause::Gating) at = i;
  EXPECT_EQ(at, 20);  // 21 gated of the window's 200 readings: more than a tenth
  // Held off for a whole window, then detected again as soon as the criterion holds.
  for (int i = 0; i < W; ++i) ASSERT_EQ(m.update(1.0, 1, 1, 0, false), DivergenceCause::None) << i;
  EXPECT_EQ(m.update(1.0, 1, 1, 0, false), DivergenceCause::Gating);
  EXPECT_STREQ(toString(DivergenceCause::Gating), "gating");
  // Occasional outliers (4 of the window's 200 readings, below the 20) never trigger it.
  DivergenceMonitor quiet(W, 1e-6);
  for (int i = 0; i < 20 * W; ++i)
    ASSERT_EQ(quiet.update(2.0, 2, i % 25 == 0 ? 1 : 0, 0, false), DivergenceCause::None) << i;
}

}  // namespace
}  // namespace itasc::test
