// itasc study (itasc/io/study.hpp) and the batch's aggregation it shares: quantiles, the chi^2
// quantile of the overconfidence test, paired seeds, determinism at any number of jobs, the
// geometry draws, and the errors of bad options.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>

#include "itasc/error.hpp"
#include "itasc/io/batch.hpp"
#include "itasc/io/study.hpp"
#include "itasc/io/task_file.hpp"
#include "itasc/sim/simulator.hpp"
#include "test_util.hpp"

namespace itasc::test {
namespace {

std::string fig3() { return sourceDir() + "/examples/fig3_plane_barrel_paper_ekf.yaml"; }

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

// Nearest rank, v[round(p (n - 1))]: the convention of the batch's p50, p90 and p99.
TEST(StudyAggregation, SortedQuantileIsTheNearestRank) {
  const std::vector<double> v = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11};
  EXPECT_EQ(sortedQuantile(v, 0.5), 6);
  EXPECT_EQ(sortedQuantile(v, 0.9), 10);
  EXPECT_EQ(sortedQuantile(v, 0.0), 1);
  EXPECT_EQ(sortedQuantile(v, 1.0), 11);
  EXPECT_EQ(sortedQuantile({4.0}, 0.99), 4.0);
  EXPECT_TRUE(std::isnan(sortedQuantile({}, 0.5)));
}

// The pooled step-time quantiles against the exact quantiles of the same samples: within one
// bin (2%), and merging two halves gives exactly the histogram of the whole.
TEST(StudyAggregation, StepTimeHistogramQuantilesWithinTwoPercent) {
  std::mt19937_64 rng(7);
  std::lognormal_distribution<double> d(std::log(3e-6), 0.8);
  std::vector<double> all;
  StepTimeHistogram h, a, b;
  for (int i = 0; i < 20000; ++i) {
    const double x = d(rng);
    all.push_back(x);
    h.add(x);
    (i % 2 ? a : b).add(x);
  }
  a.merge(b);
  std::sort(all.begin(), all.end());
  for (double p : {0.5, 0.9, 0.99, 0.999}) {
    const double exact = all[static_cast<std::size_t>(std::ceil(p * static_cast<double>(all.size()))) - 1];
    EXPECT_NEAR(h.quantile(p) / exact, 1.0, 0.02) << "p = " << p;
    EXPECT_EQ(a.quantile(p), h.quantile(p));
  }
  EXPECT_EQ(a.count(), 20000);
  EXPECT_TRUE(std::isnan(StepTimeHistogram().quantile(0.5)));
}

// The 99% quantile that defines an overconfident run, against tabulated values of chi^2
// (scipy.stats.chi2.ppf): Wilson-Hilferty is within 0.3% at the study's dimension 5.
TEST(StudyAggregation, ChiSquare99QuantileMatchesTheTable) {
  EXPECT_NEAR(chiSquareQuantile(0.99, 5), 15.0863, 15.0863 * 3e-3);
  EXPECT_NEAR(chiSquareQuantile(0.99, 10), 23.2093, 23.2093 * 2e-3);
  EXPECT_NEAR(chiSquareQuantile(0.99, 2), 9.2103, 9.2103 * 2e-2);
}

// The override is the task-file key: the hand-over chain and the plain type both load, and
// every configuration's run i starts from the same initial estimate (paired seeds). The
// particle filter's estimate is the mean of its cloud, drawn around that estimate: the same
// within the cloud's sampling error (docs/estimation.md, "The study": not exactly paired).
TEST(Study, SameSeedGivesTheSameInitialEstimateForEveryEstimator) {
  Eigen::VectorXd first;
  for (const char* config : {"ekf", "ukf", "multi_hypothesis+ekf", "multi_hypothesis", "particle", "particle+ukf"}) {
    TaskFile tf = loadTaskFileWithEstimator(fig3(), config);
    EXPECT_EQ(tf.task.estimator.hand_over, std::string(config).find('+') != std::string::npos) << config;
    Simulator sim(tf.task, tf.simulation);
    (void)drawInitialEstimate(sim, 17, 2.0);
    Eigen::VectorXd x(5);
    const auto& est = sim.controller().estimatedIndices();
    for (std::size_t k = 0; k < est.size(); ++k) x[static_cast<Eigen::Index>(k)] = sim.controller().chiu()[est[k]];
    if (first.size() == 0) first = x;
    if (std::string(config).rfind("particle", 0) != 0) {
      EXPECT_EQ(x, first) << config;
    } else {  // 1000 particles: the cloud's mean within 5 sigma / sqrt(1000) of the drawn one
      for (std::size_t k = 0; k < est.size(); ++k)
        EXPECT_LT(std::abs(x[static_cast<Eigen::Index>(k)] - first[static_cast<Eigen::Index>(k)]),
                  5 * 2.0 * tf.task.uncertainty[static_cast<std::size_t>(est[k])].sigma / std::sqrt(1000.0))
            << config << " coordinate " << k;
    }
  }
  // A configuration without a hand-over drops the file's.
  const TaskFile mh = loadTaskFileWithEstimator(sourceDir() + "/examples/fig3_plane_barrel_multi_hypothesis.yaml", "multi_hypothesis");
  EXPECT_FALSE(mh.task.estimator.hand_over);
  EXPECT_EQ(mh.task.estimator.type, EstimatorOptions::Type::MultiHypothesis);
}

TEST(Study, BadEstimatorConfigurationsNameTheOption) {
  auto load = [](const std::string& c) { return errorOf([&] { (void)loadTaskFileWithEstimator(fig3(), c); }); };
  EXPECT_NE(load("kalman").find("--estimators kalman: "), std::string::npos) << load("kalman");
  EXPECT_NE(load("kalman").find("unknown estimator type 'kalman' (ekf, ukf, particle, multi_hypothesis, smoother)"), std::string::npos);
  EXPECT_NE(load("ekf+ukf").find("a hand-over starts from estimator type particle or multi_hypothesis"), std::string::npos)
      << load("ekf+ukf");
  EXPECT_NE(load("particle+kalman").find("unknown estimator 'kalman' to hand over to"), std::string::npos)
      << load("particle+kalman");
  // The smoother as a hand-over's second stage is a configuration.
  EXPECT_EQ(loadTaskFileWithEstimator(fig3(), "particle+smoother").task.estimator.hand_over_to,
            EstimatorOptions::Type::Smoother);
  EXPECT_NE(load("particle+ekf+ukf").find("at most one hand-over"), std::string::npos);
  EXPECT_NE(load("particle+").find("--estimators particle+: "), std::string::npos);
  // A key of the file's type that the new type does not take is refused, not dropped.
  const std::string mh = errorOf([] {
    (void)loadTaskFileWithEstimator(sourceDir() + "/examples/fig3_plane_barrel_multi_hypothesis.yaml", "ekf");
  });
  EXPECT_NE(mh.find("estimator.hypotheses: applies to estimator type multi_hypothesis only"), std::string::npos) << mh;

  StudyOptions o;
  o.estimators = {"ekf"};
  o.prior_scales = {1};
  auto study = [&](const StudyOptions& s) { return errorOf([&] { (void)loadStudyTasks(fig3(), s); }); };
  StudyOptions e = o;
  e.estimators.clear();
  EXPECT_NE(study(e).find("--estimators: an empty list"), std::string::npos);
  e = o;
  e.estimators = {"ekf", ""};
  EXPECT_NE(study(e).find("--estimators: an empty entry"), std::string::npos);
  e = o;
  e.estimators = {"ekf", "ekf"};
  EXPECT_NE(study(e).find("given twice"), std::string::npos);
  e = o;
  e.prior_scales.clear();
  EXPECT_NE(study(e).find("--prior-scale: an empty list"), std::string::npos);
  for (double k : {0.0, -1.0, std::nan("")}) {
    e = o;
    e.prior_scales = {1, k};
    EXPECT_NE(study(e).find("every prior scale must be a positive, finite factor"), std::string::npos) << k;
  }
  EXPECT_EQ(study(o), "(no error)");
}

// Geometry draws: within their bounds, deterministic, and independent of the attempt number's
// neighbours (a redraw is a fresh draw of the same stream).
TEST(Study, GeometryDrawsStayWithinTheirBounds) {
  for (std::uint64_t seed = 1; seed <= 2000; ++seed) {
    const GeometryDraw g = drawGeometry(seed, static_cast<int>(seed % 3), 0.285, 1.3, 0.0);
    ASSERT_LE(g.tilt, 10.0 * M_PI / 180.0 + 1e-12);
    // The normal Rx(alpha) Ry(beta) e_z has that tilt.
    ASSERT_NEAR(std::cos(g.alpha) * std::cos(g.beta), std::cos(g.tilt), 1e-12);
    ASSERT_GE(g.radius, 0.15);
    ASSERT_LE(g.radius, 0.35);
    ASSERT_LE(std::abs(g.xu - (1.3 + g.radius - 0.285)), 0.1);
    ASSERT_LE(std::abs(g.yu), 0.1);
  }
  const GeometryDraw a = drawGeometry(5, 2, 0.285, 1.3, 0.0), b = drawGeometry(5, 2, 0.285, 1.3, 0.0);
  EXPECT_EQ(a.alpha, b.alpha);
  EXPECT_EQ(a.radius, b.radius);
  EXPECT_NE(drawGeometry(5, 1, 0.285, 1.3, 0.0).radius, a.radius);
  TaskFile tf = loadTaskFile(fig3());
  applyGeometry(tf.task, a);
  for (const auto& f : tf.task.features) {
    if (std::string(f.typeName()) == "laser_on_cylinder") {
      EXPECT_EQ(f.radius, a.radius);
    }
  }
  TaskFile known = loadTaskFile(sourceDir() + "/examples/laser_tracing_known.yaml");
  known.task.features.erase(known.task.features.begin() + 1, known.task.features.end());
  EXPECT_NE(errorOf([&] { applyGeometry(known.task, a); }).find("--geometry random"), std::string::npos);
}

// A small study, twice: on one thread and on two. Every row but the wall-clock step times is
// identical (runs depend on their seed only), and the cells are paired: the same seeds, the
// same initial-estimate redraws in every cell of one prior scale.
TEST(Study, DeterministicAtAnyNumberOfJobs) {
  StudyOptions o;
  o.estimators = {"ekf", "ukf"};
  o.prior_scales = {1, 2};
  o.runs = 4;
  o.seed = 3;
  o.duration = 1.5;  // past the 1 s transient of the NEES statistics
  o.jobs = 1;
  const StudyResult r1 = runStudy(fig3(), o);
  o.jobs = 2;
  const StudyResult r2 = runStudy(fig3(), o);
  ASSERT_EQ(r1.cells.size(), 4u);
  for (std::size_t c = 0; c < r1.cells.size(); ++c) {
    EXPECT_EQ(r1.cells[c].result.run_summaries.size(), 4u);
    for (std::size_t i = 0; i < 4; ++i) {
      nlohmann::json a = nlohmann::json::parse(r1.cells[c].result.run_summaries[i]);
      nlohmann::json b = nlohmann::json::parse(r2.cells[c].result.run_summaries[i]);
      a.erase("step_time");
      b.erase("step_time");
      EXPECT_EQ(a, b) << "cell " << c << " run " << i;
    }
    EXPECT_EQ(r1.cells[c].result.success_rate, r2.cells[c].result.success_rate);
    EXPECT_TRUE(std::isfinite(r1.cells[c].result.nees_time_average));
    EXPECT_EQ(r1.cells[c].result.nees_time_average, r2.cells[c].result.nees_time_average);
  }
  // ekf x1 and ukf x1 (cells 0 and 2) drew the same initial estimates: the same redraws.
  EXPECT_EQ(r1.cells[0].result.initial_redraws, r1.cells[2].result.initial_redraws);
  EXPECT_EQ(r1.cells[1].result.initial_redraws, r1.cells[3].result.initial_redraws);
  const nlohmann::json j = nlohmann::json::parse(r1.json);
  EXPECT_EQ(j["rows"].size(), 4u);
  EXPECT_EQ(j["rows"][3]["estimator"], "ukf");
  EXPECT_EQ(j["rows"][3]["prior_scale"], 2.0);
  // study.csv: a header and one row per cell.
  EXPECT_EQ(std::count(r1.csv.begin(), r1.csv.end(), '\n'), 5);
}

}  // namespace
}  // namespace itasc::test
