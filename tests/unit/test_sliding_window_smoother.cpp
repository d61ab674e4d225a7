// The sliding-window smoother (estimator.type smoother) against independent references:
//  - on a linear Gaussian model, the exact Kalman filter (any window, any process model);
//  - on a non-linear model, the MAP over its window (arrival cost + readings, plus the process
//    model's cost) solved from scratch by a finite-difference Gauss-Newton written here;
//  - on the fig3 task with a window over the whole run, the whole-run MAP of the readings
//    through the loops (as the start-up batch's test);
// and its handling of readings without a model, its determinism and the hand-over into it.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "itasc/estimation/hand_over_estimator.hpp"
#include "itasc/estimation/make_estimator.hpp"
#include "itasc/estimation/sliding_window_smoother.hpp"
#include "itasc/sim/simulator.hpp"
#include "task_fixtures.hpp"

namespace itasc::test {
namespace {

// A measurement function with a history: cycle k's readings are z = h_k(x), kept by cycle.
// Linear: h_k(x) = H_k x; non-linear: distances from x (2-D) to two beacons moving with k.
struct WindowedModel final : MeasurementFunction {
  int n = 3, m = 2, cycle = 0;
  bool linear = true;
  std::vector<int> slot_cycle;   // history slot -> cycle
  std::vector<int> no_model;     // cycles whose readings have no model (a loop without solution)
  explicit WindowedModel(int slots) : slot_cycle(static_cast<std::size_t>(slots), -1) {}

  Eigen::MatrixXd Hlin(int k) const {
    Eigen::MatrixXd H(m, n);
    H << std::cos(0.3 * k), std::sin(0.3 * k), 0.5, 0.2, -std::sin(0.17 * k), std::cos(0.11 * k);
    return H;
  }
  Eigen::Vector2d beacon(int k, int i) const {
    return i == 0 ? Eigen::Vector2d(2.0 + std::cos(0.2 * k), 1.0 + std::sin(0.2 * k))
                  : Eigen::Vector2d(-1.0 + 0.5 * std::sin(0.13 * k), 2.5);
  }
  bool hasModel(int k) const {
    for (int c : no_model)
      if (c == k) return false;
    return true;
  }
  Eigen::VectorXd h(int k, const Eigen::VectorXd& x) const {
    if (linear) return Hlin(k) * x;
    Eigen::VectorXd z(m);
    for (int i = 0; i < m; ++i) z[i] = (x - beacon(k, i)).norm();
    return z;
  }
  void fill(int k, const Eigen::VectorXd& x, LinearizedMeasurements& out) const {
    if (!hasModel(k)) {
      out.zhat.setConstant(std::numeric_limits<double>::quiet_NaN());
      out.H.setConstant(std::numeric_limits<double>::quiet_NaN());
      return;
    }
    if (linear) {
      out.zhat.noalias() = Hlin(k) * x;  // (allocates: this model is not under an allocation test)
      out.H = Hlin(k);
      return;
    }
    for (int i = 0; i < m; ++i) {
      const Eigen::Vector2d d = x - beacon(k, i);
      out.zhat[i] = d.norm();
      out.H.row(i) = (d / d.norm()).transpose();
    }
  }
  bool linearize(const Eigen::VectorXd& x, bool, LinearizedMeasurements& out) override {
    fill(cycle, x, out);
    return hasModel(cycle);
  }
  bool keep(int slot) override {
    slot_cycle[static_cast<std::size_t>(slot)] = cycle;
    return true;
  }
  bool linearizeKept(int slot, const Eigen::VectorXd& x, LinearizedMeasurements& out) override {
    const int k = slot_cycle[static_cast<std::size_t>(slot)];
    fill(k, x, out);
    return hasModel(k);
  }
};

LinearizedMeasurements readings(const Eigen::VectorXd& z, double sigma, int n) {
  LinearizedMeasurements m;
  m.resize(static_cast<int>(z.size()), n);
  m.z = z;
  m.sigma.setConstant(sigma);
  m.valid.setOnes();
  return m;
}

EstimatorOptions smootherOptions(int window, int iterations) {
  EstimatorOptions o;
  o.type = EstimatorOptions::Type::Smoother;
  o.window = window;
  o.iterations = iterations;
  o.gate = 1e300;
  return o;
}

// Linear Gaussian model: the smoother's estimate is the Kalman filter's, whatever the window
// (1: every reading folded into the arrival cost at once, the filter's own recursion; longer:
// the forward pass over the window is the filter from the arrival cost) and the iterations
// (a linear model's Gauss-Newton converges in one pass), with random walk, known velocity and
// fading. A cycle whose readings have no model is a pure prediction for both.
TEST(SlidingWindowSmoother, EqualsTheKalmanFilterOnALinearGaussianModel) {
  const int n = 3;
  Eigen::VectorXd x0(n), fading(n), noise(n), v(n);
  x0 << 0.5, -0.3, 1.0;
  fading << 1.0, 1.2, 1.0;
  noise << 0.0, 0.05, 0.02;  // constant, random walk (with fading), random walk with velocity
  v << 0.0, 0.0, 0.3;
  Eigen::MatrixXd P0(n, n);
  P0 << 1.0, 0.1, 0.0, 0.1, 0.5, 0.05, 0.0, 0.05, 2.0;
  const double dt = 0.01, sigma = 0.05;
  for (int window : {1, 2, 7}) {
    for (int iterations : {1, 3}) {
      WindowedModel model(window);
      model.no_model = {13, 14, 30};
      SlidingWindowSmoother s(x0, P0, fading, noise, 2, smootherOptions(window, iterations));
      Eigen::VectorXd x = x0;  // the reference Kalman filter
      Eigen::MatrixXd P = P0;
      std::mt19937 rng(3);
      std::normal_distribution<double> g(0, 1);
      Eigen::VectorXd truth(n);
      truth << 0.2, 0.1, 0.8;
      for (int k = 0; k < 60; ++k) {
        model.cycle = k;
        if (k > 0) {
          s.predict(dt, v);
          x += v * dt;
          Eigen::VectorXd l(n);
          for (int i = 0; i < n; ++i) l[i] = std::sqrt(std::pow(fading[i], dt));
          P = l.asDiagonal() * P * l.asDiagonal();
          P.diagonal() += dt * noise.cwiseAbs2();
          truth += v * dt;
        }
        Eigen::VectorXd z = model.Hlin(k) * truth;
        for (int i = 0; i < 2; ++i) z[i] += sigma * g(rng);
        LinearizedMeasurements m = readings(z, sigma, n);
        const EstimatorReport rep = s.correct(model, m);
        if (model.hasModel(k)) {
          const Eigen::MatrixXd H = model.Hlin(k);
          const Eigen::MatrixXd S = H * P * H.transpose() + sigma * sigma * Eigen::MatrixXd::Identity(2, 2);
          const Eigen::MatrixXd K = P * H.transpose() * S.inverse();
          x += K * (z - H * x);
          P = (Eigen::MatrixXd::Identity(n, n) - K * H) * P;
          P = (0.5 * (P + P.transpose())).eval();
          EXPECT_EQ(rep.used, 2);
        } else {
          EXPECT_EQ(rep.used, 0);
          EXPECT_EQ(rep.skipped, 2);
        }
        ASSERT_TRUE(matrixNear(s.mean(), x, 1e-9)) << "window " << window << ", iterations " << iterations << ", cycle " << k;
        ASSERT_TRUE(matrixNear(s.covariance(), P, 1e-9)) << "window " << window << ", iterations " << iterations << ", cycle " << k;
        EXPECT_EQ(s.size(), std::min(k + 1, window));
      }
    }
  }
}

// The MAP over the window, from scratch: unknowns the states of the window's slots
// X = (x_0 .. x_{N-1}) (for a model without process noise one state, the others follow by the
// known displacements), residuals
//   L0^-1 (x_0 - xbar_0) sqrt(w_0)       (arrival cost, Pbar_0 = L0 L0^T)
//   (z_ji - h_ji(x_j)) / sigma sqrt(w_j)  (readings; w_j = lambda^-(t_N - t_j): fading)
//   (x_j - x_{j-1} - d_j) / sqrt(q dt_j)  (random walk)
// minimised by Gauss-Newton with a central-difference Jacobian; the covariance of the newest
// state is the newest block of (J^T J)^-1.
struct Map {
  Eigen::VectorXd newest, trajectory;
  Eigen::MatrixXd covariance;
};

Map mapFromScratch(const SlidingWindowSmoother& s, const WindowedModel& model, double sigma, double lambda,
                   double q, double fading_period) {
  const int n = model.n, N = s.size();
  const bool walk = q > 0;
  const int unknowns = walk ? N * n : n;
  const Eigen::MatrixXd L0inv = Eigen::MatrixXd(s.arrivalCovariance().llt().matrixL()).inverse();
  std::vector<double> age(static_cast<std::size_t>(N), 0.0);  // t_N - t_j
  for (int j = N - 2; j >= 0; --j) age[static_cast<std::size_t>(j)] = age[static_cast<std::size_t>(j + 1)] + s.slotDt(j + 1);
  auto state = [&](const Eigen::VectorXd& X, int j) -> Eigen::VectorXd {
    if (walk) return X.segment(j * n, n);
    Eigen::VectorXd x = X;  // X is the newest state: x_j = x_N - sum_{i > j} d_i
    for (int i = N - 1; i > j; --i) x -= s.slotDisplacement(i);
    return x;
  };
  auto residuals = [&](const Eigen::VectorXd& X) {
    std::vector<double> r;
    const Eigen::VectorXd e0 = std::sqrt(std::pow(lambda, -age[0] / fading_period)) * (L0inv * (state(X, 0) - s.arrivalMean()));
    for (int i = 0; i < n; ++i) r.push_back(e0[i]);
    for (int j = 0; j < N; ++j) {
      const int k = model.slot_cycle[static_cast<std::size_t>(s.historySlot(j))];
      const Eigen::VectorXd zj = s.slotReadings(j);
      const Eigen::VectorXd hj = model.h(k, state(X, j));
      const double w = std::sqrt(std::pow(lambda, -age[static_cast<std::size_t>(j)] / fading_period));
      for (int i = 0; i < model.m; ++i) r.push_back(w * (zj[i] - hj[i]) / sigma);
      if (walk && j > 0) {
        const Eigen::VectorXd e = (state(X, j) - state(X, j - 1) - s.slotDisplacement(j)) / std::sqrt(q * s.slotDt(j));
        for (int i = 0; i < n; ++i) r.push_back(e[i]);
      }
    }
    return Eigen::Map<Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size())).eval();
  };
  Eigen::VectorXd X(unknowns);  // start from the arrival mean carried along (not the smoother's answer)
  for (int j = 0; j < (walk ? N : 1); ++j) {
    Eigen::VectorXd x = s.arrivalMean();
    for (int i = 1; i <= (walk ? j : N - 1); ++i) x += s.slotDisplacement(i);
    X.segment(j * n, n) = x;
  }
  Eigen::MatrixXd J;
  for (int it = 0; it < 60; ++it) {
    const Eigen::VectorXd r = residuals(X);
    J.resize(r.size(), unknowns);
    for (int c = 0; c < unknowns; ++c) {
      const double h = 1e-6;
      Eigen::VectorXd Xp = X, Xm = X;
      Xp[c] += h;
      Xm[c] -= h;
      J.col(c) = -(residuals(Xp) - residuals(Xm)) / (2 * h);  // d h / dX: r = z - h
    }
    const Eigen::VectorXd step = (J.transpose() * J).ldlt().solve(J.transpose() * r);
    X += step;
    if (step.cwiseAbs().maxCoeff() < 1e-13) break;
  }
  const Eigen::MatrixXd cov = (J.transpose() * J).inverse();
  Map out;
  out.trajectory = X;
  out.newest = walk ? X.segment((N - 1) * n, n) : X;
  out.covariance = walk ? cov.block((N - 1) * n, (N - 1) * n, n, n) : cov;
  return out;
}

struct MapCase {
  int window, cycles;
  double lambda, q;
};

void expectMapOverTheWindow(const MapCase& c) {
  const int n = 2;
  const double dt = 0.02, sigma = 0.01, period = 1.0;
  WindowedModel model(c.window);
  model.linear = false;
  model.n = n;
  Eigen::VectorXd x0(n), truth(n), v(n);
  x0 << 0.3, 0.4;
  truth << 0.05, 0.15;
  v << (c.q > 0 ? 0.0 : 0.1), 0.0;  // known velocity on the static model
  Eigen::MatrixXd P0 = 0.04 * Eigen::MatrixXd::Identity(n, n);
  EstimatorOptions o = smootherOptions(c.window, 20);
  o.fading_period = period;
  SlidingWindowSmoother s(x0, P0, Eigen::VectorXd::Constant(n, c.lambda), Eigen::VectorXd::Constant(n, std::sqrt(c.q)), 2, o);
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 1);
  for (int k = 0; k < c.cycles; ++k) {
    model.cycle = k;
    if (k > 0) {
      s.predict(dt, v);
      truth += v * dt;
      if (c.q > 0)
        for (int i = 0; i < n; ++i) truth[i] += std::sqrt(c.q * dt) * g(rng);
    }
    Eigen::VectorXd z = model.h(k, truth);
    for (int i = 0; i < 2; ++i) z[i] += sigma * g(rng);
    LinearizedMeasurements m = readings(z, sigma, n);
    (void)s.correct(model, m);
    if (k < 3 || k % 7 != 0) continue;
    const Map ref = mapFromScratch(s, model, sigma, c.lambda, c.q, period);
    const double scale = std::sqrt(s.covariance().diagonal().maxCoeff());
    EXPECT_TRUE(matrixNear(s.mean(), ref.newest, 1e-6 * scale))
        << "window " << c.window << " cycle " << k << "\nsmoother " << s.mean().transpose() << "\nMAP      "
        << ref.newest.transpose();
    EXPECT_TRUE(matrixNear(s.covariance(), ref.covariance, 1e-5 * ref.covariance.cwiseAbs().maxCoeff()))
        << "window " << c.window << " cycle " << k << "\nsmoother\n" << s.covariance() << "\nMAP\n" << ref.covariance;
    if (c.q > 0) {  // the smoothed trajectory is the MAP's too
      for (int j = 0; j < s.size(); ++j) {
        EXPECT_TRUE(matrixNear(s.slotEstimate(j), ref.trajectory.segment(j * n, n), 1e-6 * scale)) << "slot " << j;
      }
    }
  }
}

TEST(SlidingWindowSmoother, StaticModelEqualsTheMapOverItsWindow) { expectMapOverTheWindow({8, 40, 1.0, 0.0}); }
TEST(SlidingWindowSmoother, FadingWeightsOldReadingsInTheMapOverItsWindow) { expectMapOverTheWindow({8, 40, 3.0, 0.0}); }
TEST(SlidingWindowSmoother, RandomWalkEqualsTheTrajectoryMapOverItsWindow) { expectMapOverTheWindow({6, 30, 1.0, 0.01}); }
// The window covers the whole run: the arrival cost is the prior, the estimate the whole-run MAP.
TEST(SlidingWindowSmoother, WindowOverTheWholeRunEqualsTheWholeRunMap) { expectMapOverTheWindow({50, 43, 1.0, 0.0}); }

// fig3 without fading, a window over the whole 0.4 s run: the smoother ends at the MAP of every
// reading through the loops (each closed from scratch at (q_k, x), no smoother code), the test
// the start-up batch passes (test_estimation.cpp), with the same tolerances.
TEST(SlidingWindowSmoother, Fig3WindowOverTheRunEndsAtTheWholeRunMap) {
  TaskFile tf = loadTaskFile(sourceDir() + "/examples/fig3_plane_barrel_no_fading.yaml");
  Task& task = tf.task;
  task.estimator.type = EstimatorOptions::Type::Smoother;
  task.estimator.startup_batch = 0;  // the example's; refused with the smoother
  task.estimator.window = 450;
  task.estimator.iterations = 2;
  tf.simulation.duration = 0.4;
  Simulator sim(task, tf.simulation);
  struct Sample {
    Eigen::VectorXd q, z;
    std::vector<Vector6> chif;
  };
  std::vector<Sample> samples;
  bool failed = false;
  sim.run([&](const StepRecord& r) {
    Sample sm{*r.q_meas, *r.z, {}};
    for (int f = 0; f < task.numFeatures(); ++f) sm.chif.push_back(sim.controller().chif(f));
    samples.push_back(sm);
    failed = failed || r.status.health == CycleHealth::Failed;
  });
  ASSERT_FALSE(failed);
  const auto* s = dynamic_cast<const SlidingWindowSmoother*>(sim.controller().estimator());
  ASSERT_NE(s, nullptr);
  ASSERT_EQ(s->size(), static_cast<int>(samples.size()));
  const Eigen::VectorXd xhat = s->mean();
  const Eigen::MatrixXd P = s->covariance();
  const std::vector<int> est = task.estimatedIndices();
  const int ne = static_cast<int>(est.size());
  Eigen::VectorXd x0(ne), p0(ne);
  for (int k = 0; k < ne; ++k) {
    x0[k] = task.uncertainty[static_cast<std::size_t>(est[static_cast<std::size_t>(k)])].value;
    p0[k] = std::pow(task.uncertainty[static_cast<std::size_t>(est[static_cast<std::size_t>(k)])].sigma, 2);
  }
  Task generous = task;
  generous.consistency.max_iterations = 100;
  RobotData rd(task.robot);
  int readings = 0;
  auto residuals = [&](const Eigen::VectorXd& x) {
    Eigen::VectorXd chiu = task.uncertaintyValues();
    for (int k = 0; k < ne; ++k) chiu[est[static_cast<std::size_t>(k)]] = x[k];
    std::vector<double> out;
    for (const Sample& sm : samples) {
      forwardKinematics(task.robot, sm.q, rd);
      for (std::size_t j = 0; j < task.measurements.size(); ++j) {
        const Measurement& m = task.measurements[j];
        if (!std::isfinite(sm.z[static_cast<Eigen::Index>(j)])) continue;
        LoopData L(task, m.feature);
        L.chif = sm.chif[static_cast<std::size_t>(m.feature)];
        EXPECT_FALSE(isFailure(makeConsistent(generous, m.feature, rd, chiu, L)));
        out.push_back((sm.z[static_cast<Eigen::Index>(j)] - L.chif[m.coordinate]) / m.sigma);
      }
    }
    readings = static_cast<int>(out.size());
    return Eigen::Map<Eigen::VectorXd>(out.data(), static_cast<Eigen::Index>(out.size())).eval();
  };
  const Eigen::VectorXd r0 = residuals(xhat);
  Eigen::MatrixXd J(r0.size(), ne);
  for (int k = 0; k < ne; ++k) {
    const double h = 1e-6;
    Eigen::VectorXd xp = xhat, xm = xhat;
    xp[k] += h;
    xm[k] -= h;
    J.col(k) = (residuals(xp) - residuals(xm)) / (2 * h);
  }
  const Eigen::MatrixXd info = J.transpose() * J + Eigen::MatrixXd(p0.cwiseInverse().asDiagonal());
  const Eigen::VectorXd grad = J.transpose() * r0 + p0.cwiseInverse().cwiseProduct(xhat - x0);
  const Eigen::VectorXd gn_step = -info.ldlt().solve(grad);
  const Eigen::MatrixXd Pinv = P.inverse();
  for (int k = 0; k < ne; ++k)
    EXPECT_LT(std::abs(gn_step[k]), 1e-3 * std::sqrt(P(k, k))) << "state " << k << ": the MAP is " << gn_step[k] << " away";
  EXPECT_LT((Pinv - info).cwiseAbs().maxCoeff(), 1e-3 * info.cwiseAbs().maxCoeff());
  EXPECT_EQ(s->lastPassUsed(), readings) << "every reading in the last pass";
  std::printf("[ smoother ] %d readings; remaining Gauss-Newton step / sigma: ", readings);
  for (int k = 0; k < ne; ++k) std::printf("%.2g ", gn_step[k] / std::sqrt(P(k, k)));
  std::printf("; |P^-1 - J^T J - P0^-1| / |J^T J + P0^-1| = %.2g\n", (Pinv - info).cwiseAbs().maxCoeff() / info.cwiseAbs().maxCoeff());
}

// Two runs of the same task and seed: the same estimates, bit for bit.
TEST(SlidingWindowSmoother, RunsAreDeterministic) {
  TaskFile tf = loadTaskFile(sourceDir() + "/examples/fig3_plane_barrel_smoother.yaml");
  tf.simulation.duration = 0.3;
  auto run = [&] {
    Simulator sim(tf.task, tf.simulation);
    std::vector<double> out;
    sim.run([&](const StepRecord&) {
      const Estimator* e = sim.controller().estimator();
      for (Eigen::Index i = 0; i < e->mean().size(); ++i) out.push_back(e->mean()[i]);
      for (Eigen::Index i = 0; i < e->covariance().size(); ++i) out.push_back(e->covariance().data()[i]);
    });
    return out;
  };
  const std::vector<double> a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "entry " << i;
}

// The smoother as the second stage of a hand-over: built by makeEstimator, named, its history
// allocated by the stage; the fig3 run hands over and completes without a failed cycle.
TEST(SlidingWindowSmoother, TakesOverFromTheMultiHypothesisStartAndTheParticleFilter) {
  for (auto first : {EstimatorOptions::Type::MultiHypothesis, EstimatorOptions::Type::Particle}) {
    TaskFile tf = loadTaskFile(sourceDir() + "/examples/fig3_plane_barrel_smoother.yaml");
    tf.task.estimator.type = first;
    tf.task.estimator.particles = 200;
    tf.task.estimator.hand_over = true;
    tf.task.estimator.hand_over_to = EstimatorOptions::Type::Smoother;
    tf.task.estimator.hand_over_after = 0.1;
    tf.simulation.duration = 0.4;
    Simulator sim(tf.task, tf.simulation);
    const auto* h = dynamic_cast<const HandOverEstimator*>(sim.controller().estimator());
    ASSERT_NE(h, nullptr);
    EXPECT_EQ(std::string(h->name()), std::string(toString(first)) + "+smoother");
    EXPECT_EQ(h->windowSlots(), tf.task.estimator.window);
    int failed = 0;
    sim.run([&](const StepRecord& r) { failed += r.status.health == CycleHealth::Failed; });
    EXPECT_EQ(failed, 0);
    ASSERT_TRUE(h->handedOver());
    EXPECT_NEAR(h->handOverTime(), 0.1, 1e-9);
    const auto* s = dynamic_cast<const SlidingWindowSmoother*>(&h->second());
    ASSERT_NE(s, nullptr);
    EXPECT_EQ(s->size(), tf.task.estimator.window);  // 0.3 s of cycles since: a full window
  }
}

// A prior that is not positive definite is refused; bad options throw at configuration.
TEST(SlidingWindowSmoother, ChecksItsPriorAndOptions) {
  const Eigen::VectorXd x = Eigen::VectorXd::Zero(2), one = Eigen::VectorXd::Ones(2), zero = Eigen::VectorXd::Zero(2);
  SlidingWindowSmoother s(x, Eigen::MatrixXd::Identity(2, 2), one, zero, 2, smootherOptions(5, 2));
  Eigen::MatrixXd C(2, 2);
  C << 1, 10, 0, 1;  // symmetric part indefinite
  EXPECT_FALSE(s.restart(one, C));
  EXPECT_TRUE(matrixNear(s.mean(), x, 0.0));
  EXPECT_THROW(SlidingWindowSmoother(x, Eigen::MatrixXd::Identity(2, 2), one, zero, 2, smootherOptions(0, 2)),
               std::invalid_argument);
  EXPECT_THROW(SlidingWindowSmoother(x, Eigen::MatrixXd::Identity(2, 2), one, zero, 2, smootherOptions(5, 0)),
               std::invalid_argument);
  EXPECT_THROW(SlidingWindowSmoother(x, C, one, zero, 2, smootherOptions(5, 1)), std::invalid_argument);
}

}  // namespace
}  // namespace itasc::test
