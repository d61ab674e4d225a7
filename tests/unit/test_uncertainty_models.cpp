// The uncertainty models of include/itasc/task/uncertainty.hpp that move chi_u over time:
//  * `velocity`: the known rate chi_u-dot enters b as B chi_u-dot = -C_f M_u chi_u-dot
//    (eq. 21-23). Checked in closed loop against a run without the feed-forward, and M_u's
//    column (d chi_f / d chi_u) against a central difference in time of loops closed
//    independently (Gauss-Newton on the test's own LoopData).
//  * `random_walk`: the filter's prediction P += q^2 dt without fading, the whole filter
//    against an exact Kalman filter written here, and a Monte-Carlo NEES check.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "independent_closure.hpp"
#include "itasc/estimation/estimator.hpp"
#include "itasc/runtime/controller.hpp"
#include "task_fixtures.hpp"

namespace itasc::test {
namespace {

TaskFile example(const std::string& name) { return loadTaskFile(sourceDir() + "/examples/" + name + ".yaml"); }

// y_d and y_d-dot of every constraint at t.
void targets(const Task& task, double t, Eigen::VectorXd& yd, Eigen::VectorXd& yd_dot) {
  yd.resize(task.numConstraints());
  yd_dot.resize(task.numConstraints());
  for (int i = 0; i < task.numConstraints(); ++i)
    task.constraints[static_cast<std::size_t>(i)].trajectory.evaluate(t, yd[i], yd_dot[i]);
}

// ---------------------------------------------------------------------------------------
// velocity
// ---------------------------------------------------------------------------------------

// The laser tracing task with known geometry (laser_tracing_known.yaml) while the barrel moves
// sideways at a known constant rate: y_u^b(t) = y_u^b(0) + v t, `model: velocity`, not
// estimated. The true world is built here: each cycle the true chi_u, the true loops closed by
// Gauss-Newton on the test's own LoopData (IndependentClosure), the true outputs y(t);
// q integrated by explicit Euler from the commanded qdot, dt = 1 ms, 2 s.
//  * With the feed-forward: the Controller of the task as configured (it moves its chi_u with
//    the known velocity itself).
//  * Without it: a Controller built afresh every cycle from the same task with y_u^b constant
//    at its true value of that cycle: the model knows where the barrel is, not that it moves.
//    That this harness differs from the normal Controller only by the feed-forward is checked:
//    built with `model: velocity` at the true value, it commands the normal Controller's qdot.
// Without the feed-forward the outputs lag: with e = y - y_d, e-dot = -K_p e + dy/dt|_q (the
// robot does A qdot = y_d-dot + K_p (y_d - y), the barrel adds dy/dt|_q), so e settles at
// (dy/dt|_q) / K_p, sign included: asserted against that prediction within 10%, with dy/dt|_q
// by central differences in time. With the feed-forward the lag must be gone (below a fiftieth).
// Also, at four instants (0.5, 1, 1.5, 2 s): the Controller's M_u column of y_u^b (rows x, alpha of the barrel's
// feature) times v against the central difference in time, and the Controller's b against
// y_d-dot + K_p (y_d - y) - dy/dt|_q from the trajectories and the independent y.
TEST(VelocityModel, FeedForwardOfAMovingBarrelRemovesTheTrackingLag) {
  const TaskFile tf = example("laser_tracing_known");
  const int iy = tf.task.uncertaintyIndex("yu_b");
  const int fb = tf.task.featureIndex("b");
  ASSERT_GE(iy, 0);
  ASSERT_GE(fb, 0);
  const double v = 0.04;  // m/s: 8 cm over the run
  const double dt = 1e-3;
  const int steps = 2000;
  Task moving = tf.task;
  moving.uncertainty[static_cast<std::size_t>(iy)].model = UncertaintyModel::Velocity;
  moving.uncertainty[static_cast<std::size_t>(iy)].velocity = v;
  const Task& still = tf.task;  // y_u^b constant
  const Eigen::VectorXd chiu0 = tf.task.uncertaintyValues();
  auto trueChiu = [&](double t) {
    Eigen::VectorXd c = chiu0;
    c[iy] += v * t;
    return c;
  };
  const int n = tf.task.numJoints(), m = tf.task.numConstraints();
  // Constraint rows of the barrel's feature (b.x, b.alpha).
  std::vector<int> barrel_rows;
  for (int i = 0; i < m; ++i)
    if (tf.task.constraints[static_cast<std::size_t>(i)].output.feature == fb) barrel_rows.push_back(i);
  ASSERT_EQ(barrel_rows.size(), 2u);

  // dy/dt at fixed q: central difference in time of the independently closed outputs.
  const double h = 1e-3;  // s
  auto dydtAtFixedQ = [&](const Eigen::VectorXd& q, double t, const IndependentClosure& at) {
    // Warm-started from the true solution at t (the same branch), closed at t + h and t - h.
    IndependentClosure plus = at, minus = at;
    EXPECT_TRUE(plus.close(q, trueChiu(t + h)));
    EXPECT_TRUE(minus.close(q, trueChiu(t - h)));
    return ((plus.outputs(q) - minus.outputs(q)) / (2 * h)).eval();
  };

  struct Run {
    double rms_alpha = 0, rms_x = 0;  // RMS of y - y_d after 0.5 s
    double worst_prediction = 0;       // max |K_p (y - y_d) / (dy/dt|_q) - 1| after 0.5 s (no feed-forward)
    double mean_signed_alpha = 0, mean_predicted_alpha = 0;
    int samples = 0;
    double worst_mu = 0, worst_b = 0;  // with the feed-forward: |M_u v - dy/dt|, |b - b_ref|
  };
  auto run = [&](bool feed_forward, Run& out) {
    Controller normal(moving);
    IndependentClosure truth(tf.task);
    Eigen::VectorXd q = tf.task.q0, qdot(n), yd, yd_dot;
    double s_alpha = 0, s_x = 0;
    int counted = 0;
    int checked_b = 0, checked_harness = 0;
    for (int k = 0; k <= steps; ++k) {
      const double t = k * dt;
      const Eigen::VectorXd chiu = trueChiu(t);
      ASSERT_TRUE(truth.close(q, chiu)) << "true loops at t = " << t;
      const Eigen::VectorXd y = truth.outputs(q);
      targets(tf.task, t, yd, yd_dot);
      const bool sample = k % 500 == 0 && k > 0;  // t = 0.5, 1, 1.5, 2 s
      if (feed_forward) {
        const CycleStatus st = normal.step(t, q, qdot);
        ASSERT_NE(st.health, CycleHealth::Failed) << "t = " << t;
        ASSERT_NEAR(normal.chiu()[iy], chiu[iy], 1e-12) << "the model's barrel moves with the known velocity";
        if (sample) {
          const Eigen::VectorXd dydt = dydtAtFixedQ(q, t, truth);
          // M_u column of y_u^b, rows x and alpha (those B reads), times v, against dy/dt|_q.
          // Central difference with h = 1 ms: truncation h^2/6 |d3 chi_f / dt3| with
          // |d3 chi_f / dt3| = v^3 |d3 chi_f / d y_u^3| ~ 6.4e-5 * 10 / R^3 ~ 0.03 -> 5e-9;
          // closure error 1e-14 / h = 1e-11. Tolerance 2e-8.
          for (int i : barrel_rows) {
            const int c = tf.task.constraints[static_cast<std::size_t>(i)].output.coordinate;
            const double mu_v = normal.loop(fb).Mu(c, iy) * v;
            out.worst_mu = std::max(out.worst_mu, std::abs(mu_v - dydt[i]));
            EXPECT_NEAR(mu_v, dydt[i], 2e-8) << "M_u(" << c << ", y_u^b) v against d chi_f / dt at fixed q, t = " << t;
          }
          // alpha^b moves with y_u^b by ~1/R (x^b only through the beam's tilt, ~1e-5 m/s).
          EXPECT_GT(std::abs(dydt[barrel_rows[1]]), 0.05) << "the barrel's motion moves alpha^b (not a vacuous check)";
          // b = y_d-dot + K_p (y_d - y) + B chi_u-dot, B chi_u-dot = -dy/dt|_q (eq. 21-23).
          Eigen::VectorXd b_ref(m);
          for (int i = 0; i < m; ++i) {
            const double K = tf.task.constraints[static_cast<std::size_t>(i)].gain;
            b_ref[i] = yd_dot[i] + K * (yd[i] - y[i]) - dydt[i];
          }
          out.worst_b = std::max(out.worst_b, (normal.b() - b_ref).cwiseAbs().maxCoeff());
          EXPECT_TRUE(matrixNear(normal.b(), b_ref, 1e-7)) << "b at t = " << t;
          ++checked_b;
          // The no-feed-forward harness: a fresh Controller of the moving task at the true value
          // commands the same qdot, so the two runs differ by the feed-forward alone.
          Task fresh_task = moving;
          fresh_task.uncertainty[static_cast<std::size_t>(iy)].value = chiu[iy];
          for (int f = 0; f < fresh_task.numFeatures(); ++f) fresh_task.features[static_cast<std::size_t>(f)].initial = truth.chif(f);
          Controller fresh(fresh_task);
          Eigen::VectorXd qdot_fresh(n);
          ASSERT_NE(fresh.step(t, q, qdot_fresh).health, CycleHealth::Failed);
          EXPECT_TRUE(matrixNear(qdot_fresh, qdot, 1e-9)) << "harness against the normal Controller, t = " << t;
          ++checked_harness;
        }
      } else {
        Task fresh_task = still;
        fresh_task.uncertainty[static_cast<std::size_t>(iy)].value = chiu[iy];
        for (int f = 0; f < fresh_task.numFeatures(); ++f) fresh_task.features[static_cast<std::size_t>(f)].initial = truth.chif(f);
        Controller fresh(fresh_task);
        const CycleStatus st = fresh.step(t, q, qdot);
        ASSERT_NE(st.health, CycleHealth::Failed) << "t = " << t;
        if (t >= 0.5 && k % 10 == 0) {
          const Eigen::VectorXd dydt = dydtAtFixedQ(q, t, truth);
          for (int i : barrel_rows) {
            const double K = tf.task.constraints[static_cast<std::size_t>(i)].gain;
            // dy/dt|_q / K_p, the lag predicted for a first-order loop; compared where it is
            // not tiny (x^b moves with y_u^b only through the beam's small tilt).
            if (std::abs(dydt[i]) > 1e-3)
              out.worst_prediction = std::max(out.worst_prediction, std::abs(K * (y[i] - yd[i]) / dydt[i] - 1));
          }
          const int ia = barrel_rows[1];
          out.mean_signed_alpha += y[ia] - yd[ia];
          out.mean_predicted_alpha += dydt[ia] / tf.task.constraints[static_cast<std::size_t>(ia)].gain;
          ++out.samples;
        }
      }
      if (t >= 0.5) {
        s_x += std::pow(y[barrel_rows[0]] - yd[barrel_rows[0]], 2);
        s_alpha += std::pow(y[barrel_rows[1]] - yd[barrel_rows[1]], 2);
        ++counted;
      }
      q += dt * qdot;
    }
    out.rms_x = std::sqrt(s_x / counted);
    out.rms_alpha = std::sqrt(s_alpha / counted);
    if (out.samples > 0) {
      out.mean_signed_alpha /= out.samples;
      out.mean_predicted_alpha /= out.samples;
    }
    if (feed_forward) {
      EXPECT_EQ(checked_b, 4);
      EXPECT_EQ(checked_harness, 4);
    }
  };
  Run with, without;
  run(true, with);
  if (HasFatalFailure()) return;
  run(false, without);
  if (HasFatalFailure()) return;
  std::printf("barrel at %.3f m/s: RMS alpha^b error %.3g rad with the feed-forward, %.3g rad without "
              "(x^b: %.3g, %.3g m); without: lag / predicted lag - 1 at most %.3g, mean alpha lag %.4g (predicted %.4g); "
              "max |M_u v - d chi_f/dt| %.2g, max |b - b_ref| %.2g\n",
              v, with.rms_alpha, without.rms_alpha, with.rms_x, without.rms_x, without.worst_prediction,
              without.mean_signed_alpha, without.mean_predicted_alpha, with.worst_mu, with.worst_b);
  // The lag without the feed-forward: |M_u v| / K_p ~ 0.04 * 3.5 / 20 = 7e-3 rad.
  EXPECT_GT(without.rms_alpha, 2e-3) << "the barrel's motion must disturb the run without feed-forward";
  EXPECT_LT(without.worst_prediction, 0.1) << "the lag without feed-forward is (dy/dt|_q) / K_p, sign included";
  EXPECT_GT(without.mean_signed_alpha * without.mean_predicted_alpha, 0.0);
  // With it, the lag is gone: a fiftieth of the lag (what is left is Euler's O(dt) error).
  EXPECT_LT(with.rms_alpha, 0.02 * without.rms_alpha) << "feed-forward B chi_u-dot must remove the lag";
  EXPECT_LT(with.rms_alpha, 1e-4);
}

// ---------------------------------------------------------------------------------------
// random_walk
// ---------------------------------------------------------------------------------------

// predict(dt, v) of a random walk without fading: x += v dt and P += diag(q^2) dt, the
// off-diagonal terms untouched, for several dt (q in unit/sqrt(s)).
TEST(RandomWalkModel, PredictGrowsTheCovarianceByQSquaredDtWithoutFading) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0, 1);
  Eigen::MatrixXd A(3, 3);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) A(i, j) = 0.1 * g(rng);
  const Eigen::MatrixXd P0 = A * A.transpose() + 1e-3 * Eigen::MatrixXd::Identity(3, 3);
  const Eigen::Vector3d x0(0.3, -0.1, 2.0), vel(0.5, 0.0, -0.25), q(2e-3, 0.3, 0.0);
  for (double dt : {1e-4, 1e-3, 0.02, 0.5}) {
    ExtendedKalmanFilter ekf(x0, P0, Eigen::VectorXd::Ones(3), q, 1, EstimatorOptions{});
    ekf.predict(dt, vel);
    Eigen::MatrixXd P_ref = P0;
    P_ref.diagonal() += q.cwiseAbs2() * dt;
    EXPECT_TRUE(matrixNear(ekf.covariance(), P_ref, 1e-15)) << "dt " << dt;
    EXPECT_TRUE(matrixNear(ekf.mean(), x0 + vel * dt, 1e-15)) << "dt " << dt;
    // Many small steps add up to the same growth as one (a random walk's variance is linear in t).
    ExtendedKalmanFilter steps(x0, P0, Eigen::VectorXd::Ones(3), q, 1, EstimatorOptions{});
    for (int k = 0; k < 100; ++k) steps.predict(dt / 100, Eigen::VectorXd::Zero(3));
    EXPECT_TRUE(matrixNear(steps.covariance(), P_ref, 1e-13)) << "100 steps of dt/100, dt " << dt;
  }
}

// The Controller hands the model's process noise and known velocity to the filter: with
// readings missing (no update) the covariance of the estimated coordinates grows by
// process_noise^2 dt between two cycles, that of constant ones not at all, and the mean of a
// `velocity` coordinate moves by velocity dt.
TEST(RandomWalkModel, ControllerPredictsWithEachCoordinatesModel) {
  TaskFile tf = example("fig3_plane_barrel_paper_ekf");  // fading groups: plane 1.1, barrel 1.12
  Task& task = tf.task;
  task.fading_groups.clear();  // no fading: the growth is the process noise's alone
  const int ih = task.uncertaintyIndex("h_a"), ix = task.uncertaintyIndex("xu_b");
  task.uncertainty[static_cast<std::size_t>(ih)].model = UncertaintyModel::RandomWalk;
  task.uncertainty[static_cast<std::size_t>(ih)].process_noise = 3e-3;
  task.uncertainty[static_cast<std::size_t>(ix)].model = UncertaintyModel::Velocity;
  task.uncertainty[static_cast<std::size_t>(ix)].velocity = 0.02;
  task.uncertainty[static_cast<std::size_t>(ix)].process_noise = 5e-3;
  Controller c(task);
  const std::vector<int>& est = c.estimatedIndices();
  const Eigen::VectorXd none = Eigen::VectorXd::Constant(2, std::numeric_limits<double>::quiet_NaN());
  Eigen::VectorXd qdot(task.numJoints());
  (void)c.step(0.0, task.q0, none, qdot);
  const Eigen::MatrixXd P0 = c.estimator()->covariance();
  const Eigen::VectorXd x0 = c.estimator()->mean();
  const double dt = 0.01;
  const CycleStatus st = c.step(dt, task.q0, none, qdot);
  EXPECT_EQ(st.estimator.used, 0);
  Eigen::MatrixXd P_ref = P0;
  Eigen::VectorXd x_ref = x0;
  for (std::size_t k = 0; k < est.size(); ++k) {
    const UncertaintyCoordinate& u = task.uncertainty[static_cast<std::size_t>(est[k])];
    const double q = u.model == UncertaintyModel::Constant ? 0.0 : u.process_noise;
    P_ref(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k)) += q * q * dt;
    x_ref[static_cast<Eigen::Index>(k)] += (u.model == UncertaintyModel::Velocity ? u.velocity : 0.0) * dt;
  }
  EXPECT_TRUE(matrixNear(c.estimator()->covariance(), P_ref, 1e-15));
  EXPECT_TRUE(matrixNear(c.estimator()->mean(), x_ref, 1e-15));
  EXPECT_GT((P_ref - P0).cwiseAbs().maxCoeff(), 1e-8) << "a visible growth";
}

// A linear 2-state problem with random walks: readings z = H_k x + v with H_k turning over
// time, one or two readings per step, dt = 10 ms, 3000 steps. ExtendedKalmanFilter against an
// exact Kalman filter written here (batch update in the standard form with an explicit
// inverse), step by step, to 1e-12 (states and covariances are O(0.01 .. 1)). No gate.
TEST(RandomWalkModel, FilterEqualsAnExactKalmanFilterOnALinearProblem) {
  std::mt19937 rng(12);
  std::normal_distribution<double> g(0, 1);
  const int n = 2;
  const double dt = 0.01;
  const Eigen::Vector2d q(0.3, 0.8), vel(0.1, -0.05);  // unit/sqrt(s), unit/s
  Eigen::Vector2d x(0.5, -0.2);
  Eigen::Matrix2d P;
  P << 0.04, 0.01, 0.01, 0.09;
  EstimatorOptions o;
  o.gate = 1e300;
  ExtendedKalmanFilter ekf(x, P, Eigen::VectorXd::Ones(n), q, 2, o);
  Eigen::Vector2d truth(0.55, -0.25);
  double worst_x = 0, worst_P = 0;
  for (int k = 1; k <= 3000; ++k) {
    for (int i = 0; i < n; ++i) truth[i] += vel[i] * dt + q[i] * std::sqrt(dt) * g(rng);
    const int m = 1 + k % 2;
    Eigen::MatrixXd H(m, n);
    Eigen::VectorXd sigma(m), z(m);
    for (int j = 0; j < m; ++j) {
      const double a = 0.013 * k + 1.7 * j;
      H(j, 0) = std::cos(a);
      H(j, 1) = 0.5 * std::sin(a) + 0.2;
      sigma[j] = 0.05 + 0.05 * j;
      z[j] = H.row(j).dot(truth) + sigma[j] * g(rng);
    }
    // Reference: x- = x + v dt, P- = P + Q dt; K = P- H^T (H P- H^T + R)^-1,
    // x+ = x- + K (z - H x-), P+ = (I - K H) P-.
    x += vel * dt;
    P += Eigen::Matrix2d(q.cwiseAbs2().asDiagonal()) * dt;
    const Eigen::MatrixXd R = sigma.cwiseAbs2().asDiagonal();
    const Eigen::MatrixXd K = P * H.transpose() * (H * P * H.transpose() + R).inverse();
    x += K * (z - H * x);
    P = (Eigen::Matrix2d::Identity() - K * H) * P;
    P = 0.5 * (P + P.transpose()).eval();
    // The filter under test.
    ekf.predict(dt, vel);
    LinearizedMeasurements lm;
    lm.resize(m, n);
    lm.H = H;
    lm.zhat = H * ekf.mean();
    lm.z = z;
    lm.sigma = sigma;
    lm.valid.setOnes();
    const EstimatorReport rep = ekf.correct(lm);
    ASSERT_EQ(rep.used, m) << "step " << k;
    worst_x = std::max(worst_x, (ekf.mean() - x).cwiseAbs().maxCoeff());
    worst_P = std::max(worst_P, (ekf.covariance() - P).cwiseAbs().maxCoeff());
    ASSERT_TRUE(matrixNear(ekf.mean(), x, 1e-12)) << "mean, step " << k;
    ASSERT_TRUE(matrixNear(ekf.covariance(), P, 1e-12)) << "covariance, step " << k;
  }
  std::printf("random walk, 3000 steps: max |x - x_KF| %.2g, max |P - P_KF| %.2g (P(0,0) %.3g)\n", worst_x, worst_P, P(0, 0));
  // The random walk keeps the filter open: the steady-state variance is set by q, not ~1/k.
  EXPECT_GT(P(0, 0), 1e-3);
}

// The Wilson-Hilferty approximation of the chi-square quantile with k degrees of freedom at
// the standard normal quantile zp (relative error < 1e-3 for k >= 100).
double chiSquareQuantile(double k, double zp) {
  const double a = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - a + zp * std::sqrt(a), 3);
}

// Monte-Carlo consistency: 400 runs (seed 13) of a random-walking 2-state truth (q = 0.2 and
// 0.1 unit/sqrt(s), dt = 10 ms, 300 steps) seen through one turning linear reading per step
// (sigma 0.05), the initial truth drawn from the filter's prior. At the final step the sum over
// runs of the NEES e^T P^-1 e of an exact filter is chi-square with 2 * 400 = 800 degrees of
// freedom; its average NEES lies in [1.69, 2.35] (the 99.9% two-sided chi-square band, about
// +-3.29 standard deviations of the average, sqrt(2 * 2 / 400) = 0.1) with probability 0.999.
// Checked at the final step and at step 150 (each its own band; measured 2.03 and 1.97). The same runs with the process noise left
// out of the filter (a constant model on a moving truth) must fall far above the band: the
// check has power.
TEST(RandomWalkModel, MonteCarloNeesOfARandomWalkingTruthLiesInItsChiSquareBand) {
  const int runs = 400, steps = 300, n = 2;
  const double dt = 0.01, sigma = 0.05;
  const Eigen::Vector2d q(0.2, 0.1);
  const Eigen::Vector2d x0(1.0, -0.5);
  const Eigen::Matrix2d P0 = Eigen::Vector2d(0.01, 0.04).asDiagonal();
  std::mt19937 rng(13);
  std::normal_distribution<double> g(0, 1);
  EstimatorOptions o;
  o.gate = 1e300;  // no reading is discarded: the band is that of the exact filter
  double nees_mid = 0, nees_end = 0, nees_end_wrong = 0;
  for (int r = 0; r < runs; ++r) {
    Eigen::Vector2d truth(x0[0] + 0.1 * g(rng), x0[1] + 0.2 * g(rng));
    ExtendedKalmanFilter ekf(x0, P0, Eigen::VectorXd::Ones(n), q, 1, o);
    ExtendedKalmanFilter wrong(x0, P0, Eigen::VectorXd::Ones(n), Eigen::VectorXd::Zero(n), 1, o);
    LinearizedMeasurements lm;
    lm.resize(1, n);
    lm.sigma[0] = sigma;
    lm.valid.setOnes();
    for (int k = 1; k <= steps; ++k) {
      for (int i = 0; i < n; ++i) truth[i] += q[i] * std::sqrt(dt) * g(rng);
      const double a = 0.05 * k + 0.3 * r;
      lm.H(0, 0) = std::cos(a);
      lm.H(0, 1) = std::sin(a);
      lm.z[0] = lm.H.row(0).dot(truth) + sigma * g(rng);
      for (ExtendedKalmanFilter* f : {&ekf, &wrong}) {
        f->predict(dt, Eigen::VectorXd::Zero(n));
        lm.zhat[0] = lm.H.row(0).dot(f->mean());
        ASSERT_EQ(f->correct(lm).used, 1);
      }
      auto nees = [&](const ExtendedKalmanFilter& f) {
        const Eigen::Vector2d e = f.mean() - truth;
        return e.dot(f.covariance().ldlt().solve(e));
      };
      if (k == steps / 2) nees_mid += nees(ekf);
      if (k == steps) {
        nees_end += nees(ekf);
        nees_end_wrong += nees(wrong);
      }
    }
  }
  nees_mid /= runs;
  nees_end /= runs;
  nees_end_wrong /= runs;
  const double dof = n * runs;
  const double lo = chiSquareQuantile(dof, -3.2905) / runs, hi = chiSquareQuantile(dof, 3.2905) / runs;
  std::printf("random walk, %d runs: average NEES %.3f (step %d), %.3f (step %d), band [%.3f, %.3f]; "
              "without the process noise in the filter %.3g\n",
              runs, nees_mid, steps / 2, nees_end, steps, lo, hi, nees_end_wrong);
  EXPECT_GT(nees_mid, lo);
  EXPECT_LT(nees_mid, hi);
  EXPECT_GT(nees_end, lo);
  EXPECT_LT(nees_end, hi);
  EXPECT_GT(nees_end_wrong, 3 * hi) << "a filter without the random walk must be overconfident";
}

}  // namespace
}  // namespace itasc::test
