#pragma once
// Shared benchmark helpers: a sink that the optimiser cannot remove, and a checksum per
// benchmark (Google Benchmark 1.7.1's DoNotOptimize on a local double has returned garbage
// with g++ 12, see PITFALLS.md: results escape through this volatile sink instead).

#include <benchmark/benchmark.h>

#include <map>
#include <set>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace itasc::bench {

inline volatile double g_sink = 0.0;

/// Checksums per benchmark name, printed at the end so that a benchmark that measures
/// nothing (a constant checksum of zero) shows it.
std::map<std::string, double>& checksums();

/// Notes per benchmark (e.g. a peer's agreement with itasc), printed at the end.
std::map<std::string, std::string>& notes();

inline void sink(const char* name, double v) {
  g_sink = g_sink + v;
  checksums()[name] += v;
}

/// The same seeded configurations for every peer.
std::vector<Eigen::VectorXd> seededConfigurations(int n_joints, int count, unsigned seed = 42);

/// The task file that BM_itasc_CycleScaling/n generates (bench_scaling.cpp); `plain`: the
/// timed configuration (plain EKF), otherwise the one its states are recorded with.
std::string scalingTask(int n, bool plain);

}  // namespace itasc::bench
