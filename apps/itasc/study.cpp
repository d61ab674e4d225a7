// itasc study: the command (commands.hpp). The study itself is the library's
// (itasc/io/study.hpp); this checks the command line, writes the table and draws the figure.
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

#include "commands.hpp"
#include "itasc/error.hpp"
#include "itasc/io/study.hpp"

namespace itasc::cli {

namespace {

double parseScale(const std::string& s) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE)
    throw ConfigError("--prior-scale " + s + ": not a number (a comma-separated list of positive factors, e.g. 1,2,3,5)");
  return v;
}

std::uint64_t parseSeed(const std::string& s, const std::string& range) {
  if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos)
    throw ConfigError("--seed-range " + range + ": expected A:B with non-negative integer seeds A <= B");
  return std::stoull(s);
}

// "a,b,,c" -> {"a", "b", "", "c"}; "" -> {} (an empty list, which the study refuses by name).
std::vector<std::string> splitList(const std::string& s) {
  std::vector<std::string> v;
  if (s.empty()) return v;
  std::size_t from = 0;
  for (std::size_t comma; (comma = s.find(',', from)) != std::string::npos; from = comma + 1) v.push_back(s.substr(from, comma - from));
  v.push_back(s.substr(from));
  return v;
}

void writeFile(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p);
  f << text;
  if (!f) throw ConfigError(p.string() + ": write failed");
}

}  // namespace

int runStudy(const StudyArgs& a) {
  StudyOptions o;
  o.estimators = splitList(a.estimators);
  for (const auto& s : splitList(a.prior_scales)) {
    if (s.empty()) throw ConfigError("--prior-scale " + a.prior_scales + ": an empty entry in the list (e.g. 1,2,3,5)");
    o.prior_scales.push_back(parseScale(s));
  }
  if (!a.seed_range.empty()) {
    if (a.seed || a.runs) throw ConfigError("--seed-range replaces --seed and --runs: give one or the other");
    const auto colon = a.seed_range.find(':');
    if (colon == std::string::npos) throw ConfigError("--seed-range " + a.seed_range + ": expected A:B (seeds A..B inclusive)");
    const std::uint64_t lo = parseSeed(a.seed_range.substr(0, colon), a.seed_range);
    const std::uint64_t hi = parseSeed(a.seed_range.substr(colon + 1), a.seed_range);
    if (hi < lo || hi - lo >= 100000000)
      throw ConfigError("--seed-range " + a.seed_range + ": expected A <= B and at most 1e8 seeds");
    o.seed = lo;
    o.runs = static_cast<int>(hi - lo + 1);
  } else {
    if (!a.runs) throw ConfigError("--runs: required (or --seed-range A:B)");
    o.runs = *a.runs;
    o.seed = a.seed.value_or(1);
  }
  o.jobs = a.jobs;
  o.random_geometry = a.geometry == "random";
  if (a.duration) {
    if (!(*a.duration > 0) || !std::isfinite(*a.duration))
      throw ConfigError("--duration: must be a positive, finite number of seconds");
    o.duration = *a.duration;
  }
  (void)loadStudyTasks(a.task, o);  // every option and configuration checked before --out is touched
  const std::string plot_script = dataDir() + "/tools/itasc_study_plot.py";
  if (!a.no_plot && !std::filesystem::exists(plot_script))
    throw ConfigError(plot_script + ": the plotting script is missing (--no-plot writes the table only)");

  const auto t0 = std::chrono::steady_clock::now();
  const StudyResult r = itasc::runStudy(a.task, o, [](const std::string& line) {
    std::printf("itasc: study: %s\n", line.c_str());
    std::fflush(stdout);
  });
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // Everything goes to *.partial first and is renamed when complete.
  namespace fs = std::filesystem;
  const fs::path out(a.out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw ConfigError(a.out + ": cannot create the output directory: " + ec.message());
  const fs::path runs_partial = out / "runs.partial";
  fs::remove_all(runs_partial, ec);
  fs::create_directories(runs_partial, ec);
  if (ec) throw ConfigError(runs_partial.string() + ": cannot create: " + ec.message());
  for (const auto& c : r.cells) {
    std::string text;
    for (const auto& line : c.result.run_summaries) text += line + "\n";
    char name[200];
    std::snprintf(name, sizeof name, "%s_x%g.jsonl", c.estimator.c_str(), c.prior_scale);
    writeFile(runs_partial / name, text);
  }
  writeFile(out / "study.json.partial", r.json + "\n");
  writeFile(out / "study.csv.partial", r.csv);
  fs::remove_all(out / "runs", ec);
  fs::rename(runs_partial, out / "runs");
  fs::rename(out / "study.json.partial", out / "study.json");
  fs::rename(out / "study.csv.partial", out / "study.csv");
  std::printf("itasc: study of %zu configuration(s) x %zu prior scale(s) x %d runs (seeds %llu..%llu) in %.1f s: %s/study.json, "
              "%s/study.csv, %s/runs/\n",
              o.estimators.size(), o.prior_scales.size(), o.runs, static_cast<unsigned long long>(o.seed),
              static_cast<unsigned long long>(o.seed + static_cast<std::uint64_t>(o.runs) - 1), secs, a.out.c_str(),
              a.out.c_str(), a.out.c_str());
  if (!a.no_plot) {
    // Debian's matplotlib belongs to the system interpreter (as itasc plot).
    const char* py = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
    const std::string cmd = std::string(py) + " '" + plot_script + "' '" + a.out + "'";
    std::fflush(stdout);
    if (std::system(cmd.c_str()) != 0)
      throw std::runtime_error("the figure failed (" + cmd + "); study.json and study.csv are complete");
  }
  return 0;
}

}  // namespace itasc::cli
