// itasc_bench: itasc against its peers, side by side in the same run.
//
// After the benchmarks, prints the checksum of each benchmark and the ratio of each
// peer/itasc pair of medians (or means, without repetitions), then the scaling summary of
// BM_itasc_CycleScaling/N (time per cycle and per feature, time(16) / time(2)).
// `itasc_bench --print_scaling_task=N[,plain]` prints the task file that benchmark generates.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "bench_util.hpp"

namespace itasc::bench {

std::map<std::string, double>& checksums() {
  static std::map<std::string, double> c;
  return c;
}

std::map<std::string, std::string>& notes() {
  static std::map<std::string, std::string> n;
  return n;
}

std::vector<Eigen::VectorXd> seededConfigurations(int n_joints, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  std::vector<Eigen::VectorXd> qs;
  for (int i = 0; i < count; ++i) {
    Eigen::VectorXd q(n_joints);
    for (int j = 0; j < n_joints; ++j) q[j] = u(rng);
    qs.push_back(q);
  }
  return qs;
}

namespace {

// Collects per-benchmark times to print peer/itasc ratios at the end.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      const std::string name = r.benchmark_name();
      const bool aggregate = r.run_type == Run::RT_Aggregate;
      if (aggregate && r.aggregate_name != "median") continue;
      std::string base = r.run_name.function_name;  // with its argument: BM_x/16
      if (!r.run_name.args.empty()) base += "/" + r.run_name.args;
      times_[base] = r.GetAdjustedRealTime();
      cpu_times_[base] = r.GetAdjustedCPUTime();
      if (aggregate) have_median_.insert(base);
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\nchecksums (a benchmark that measures nothing shows 0 or nan):\n");
    for (const auto& [name, sum] : checksums()) std::printf("  %-40s %.6g\n", name.c_str(), sum);
    if (!notes().empty()) std::printf("\nnotes:\n");
    for (const auto& [name, note] : notes()) std::printf("  %-40s %s\n", name.c_str(), note.c_str());
    std::printf("\nratios (peer / itasc, %s):\n", have_median_.empty() ? "single runs" : "medians");
    for (const auto& [name, t] : times_) {
      if (name.rfind("BM_itasc_", 0) != 0) continue;
      const std::string what = name.substr(9);
      for (const char* peer : {"BM_kdl_", "BM_peer_"}) {
        auto it = times_.find(peer + what);
        if (it != times_.end())
          std::printf("  %-24s %s%s %.1f ns vs itasc %.1f ns: %.2fx\n", what.c_str(), peer + 3, what.c_str(),
                      it->second, t, it->second / t);
      }
    }
    scalingSummary();
  }

 private:
  // BM_itasc_CycleScaling/N: per cycle and per feature, and time(16) / time(2) (at most 10:
  // at most linear growth from 2 to 16 features).
  // With BM_itasc_SolveScaling/N: the velocity solve's part and the rest of the cycle.
  void scalingSummary() const {
    for (const auto* times : {&times_, &cpu_times_}) {
      std::map<int, double> t, solve;
      for (const auto& [name, v] : *times) {
        for (auto [prefix, into] : {std::pair{std::string("BM_itasc_CycleScaling/"), &t},
                                    std::pair{std::string("BM_itasc_SolveScaling/"), &solve}})
          if (name.rfind(prefix, 0) == 0) (*into)[std::stoi(name.substr(prefix.size()))] = v;
      }
      if (t.empty()) return;
      std::printf("\nscaling (BM_itasc_CycleScaling, %s, %s; solve: BM_itasc_SolveScaling, rest = cycle - solve):\n",
                  have_median_.empty() ? "single runs" : "medians", times == &times_ ? "wall clock" : "CPU time");
      for (const auto& [n, v] : t) {
        std::printf("  N = %2d  %10.1f ns per cycle  %8.1f ns per feature", n, v, v / n);
        if (solve.count(n)) std::printf("  solve %10.1f ns  rest %9.1f ns", solve.at(n), v - solve.at(n));
        std::printf("\n");
      }
      if (solve.count(2) && solve.count(16) && t.count(2) && t.count(16))
        std::printf("  rest(16) / rest(2) = %.2f\n", (t[16] - solve[16]) / (t[2] - solve[2]));
      if (t.count(2) && t.count(16)) {
        const double r = t[16] / t[2];
        std::printf("  time(16) / time(2) = %.2f (limit 10; linear growth: 8): %s\n", r, r <= 10.0 ? "met" : "NOT MET");
      }
    }
  }

  std::map<std::string, double> times_, cpu_times_;
  std::set<std::string> have_median_;
};

}  // namespace
}  // namespace itasc::bench

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::strncmp(argv[i], "--print_scaling_task=", 21) == 0) {
      const std::string v = argv[i] + 21;
      std::fputs(itasc::bench::scalingTask(std::stoi(v), v.find("plain") != std::string::npos).c_str(), stdout);
      return 0;
    }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  itasc::bench::RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
