#pragma once
// Logs and summaries of a simulated run:
//  * log.csv: a header row, then one row per cycle (with a log rate, simulation.log_rate or
//    itasc run --log-rate: the first cycle of every period 1/rate, RowDecimator; the summary
//    is still computed over every cycle); numbers in the shortest round-trip form
//    (std::to_chars: the same in every locale), an empty field where there is no value.
//    Columns: t; q_<joint>; qdot_<joint>; y_<constraint>; yd_<constraint>;
//    chif_<feature>_<coordinate>; per laser feature spot_<f>_x|y|z (world position of the
//    true spot, by ray casting) and spotsurf_<f>_<c1>|<c2> (its coordinates on the true
//    surface); z_<measurement>; est_<u>, sigma_<u>, true_<u> per uncertainty coordinate;
//    nees; task_scale; saturated; bounds_active (tasks with output bounds only: the inequality
//    rows held at a bound); health (0 ok, 1 degraded, 2 failed); held (1: the robot
//    holds, a controlled stop); health_<feature> per feature (ok, degraded, dropped,
//    re-acquiring, held: FeatureHealth).
//  * summary.json: tracking errors, status counts, estimation results, step-time statistics.
// Files are written as <name>.partial and renamed when complete.

#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "itasc/io/row_decimator.hpp"
#include "itasc/sim/simulator.hpp"

namespace itasc {

struct SummaryOptions {
  double transient = 1.0;          ///< s: tracking statistics "after transient" start here
  double length_tolerance = 2e-3;  ///< m: an estimate of a length has converged within this
  double angle_tolerance = 0.3 * M_PI / 180.0;  ///< rad: the same for angles
};

class RunLog {
 public:
  /// Opens DIR/log.csv.partial (creating DIR). `write_csv` false: summary only (batches).
  /// `write_csv` with an empty DIR: no file, the rows go to the value sink only (setValueSink).
  RunLog(const Simulator& sim, const std::string& dir, bool write_csv = true, SummaryOptions opt = {});
  void record(const StepRecord& r);
  /// Whether the last record() wrote a row to log.csv (the rows the view data follows).
  bool wroteRow() const { return wrote_row_; }
  /// Writes summary.json and moves the files into place. Returns the summary as JSON text.
  std::string finish(const std::string& task_path);
  /// Hands the CSV rows written so far to the file (a reader that follows a run: the Python
  /// module's Simulator.log()).
  void flush() { if (file_) out_.flush(); }
  /// Also hands every value of each CSV row to `values` as a number (NaN for an empty field), in
  /// column order: a reader without parsing (the Python module). nullptr: off.
  void setValueSink(std::vector<double>* values) { values_ = values; }
  /// The CSV header line (empty when the log writes no CSV).
  const std::string& header() const { return header_; }
  /// The summary without writing anything (for batches).
  std::string summaryJson(const std::string& task_path) const;

  /// Observability warnings: when the set of coordinates the readings could not see changed.
  const std::vector<std::string>& warnings() const { return warnings_; }
  /// NEES of every cycle (empty when nothing is estimated).
  const std::vector<double>& neesHistory() const { return nees_; }
  /// Whether every estimate has entered its tolerance and stayed there to the end.
  bool allConverged() const;
  /// Latest time at which an estimate entered its tolerance for good (NaN if one never did).
  double convergenceTime() const;

  /// What was not served, for a warning each (a feature out of the cycle, or the robot held, for
  /// more than `warn_fraction` of the cycles), naming the feature and its time spans.
  std::vector<std::string> serviceWarnings(double warn_fraction = 0.01) const;
  /// Fraction of the cycles in which the robot held.
  double heldFraction() const { return rows_ ? static_cast<double>(held_) / static_cast<double>(rows_) : 0.0; }

  /// Whether uncertainty coordinate i is an angle (drives a rotation somewhere).
  static bool isAngle(const Task& task, int i);

 private:
  void put(double v);
  void putRaw(const char* s);
  const Simulator& sim_;
  std::string dir_;
  bool csv_;
  SummaryOptions opt_;
  std::vector<char> buffer_;
  std::ofstream out_;
  std::vector<char> line_;
  RowDecimator decimator_;  // log.csv's rows (simulation.log_rate)
  bool wrote_row_ = false;
  std::vector<double>* values_ = nullptr;
  std::string header_;
  bool file_ = false;
  // Accumulated statistics.
  struct Stat {
    double sum2 = 0, max = 0;
    long n = 0;
    double sum2_after = 0, max_after = 0;
    long n_after = 0;
    void add(double e, bool after) {
      e = std::abs(e);
      sum2 += e * e;
      max = std::max(max, e);
      ++n;
      if (after) {
        sum2_after += e * e;
        max_after = std::max(max_after, e);
        ++n_after;
      }
    }
  };
  std::vector<Stat> tracking_, spot_tracking_;
  std::vector<Stat> served_tracking_;  // per constraint: the cycles its row is served (FeatureHealth::servedRows)
  std::vector<int> spot_constraint_feature_, spot_constraint_coord_;
  std::vector<double> step_times_;
  std::vector<double> enter_time_;  // per estimated coordinate: time it last entered tolerance (NaN: outside)
  std::vector<double> last_error_, initial_;
  std::vector<double> nees_;
  std::vector<std::string> warnings_;
  std::uint64_t unobservable_ = 0;
  long health_[3] = {0, 0, 0};
  long inequality_active_ = 0;  // cycles with an output inequality at a bound (tasks with bounds)
  long active_set_ = 0, box_path_ = 0;  // cycles the active set refined a level; solved by the box path
  bool has_bounds_ = false;
  long damped_ = 0, scaled_ = 0, level_not_achieved_ = 0, loop_degraded_ = 0, loop_failed_ = 0;
  long watchdog_ = 0, joint_limited_ = 0, bad_reference_ = 0, est_lockouts_ = 0, est_used_ = 0, est_skipped_ = 0, est_gated_ = 0, est_rejected_ = 0, invalid_input_ = 0, nan_in_log_ = 0;
  long est_spread_reductions_ = 0, est_sigma_failed_ = 0;  // UKF only
  // Particle filter / multi-hypothesis start / hand-over (issue 12).
  long est_updates_ = 0, est_resampled_ = 0, est_tempered_ = 0, est_tempering_count_ = 0;
  double est_ess_sum_ = 0, est_ess_min_ = 1e300, est_tempering_sum_ = 0, est_hand_over_time_ = -1;
  int est_hypotheses_last_ = 0;
  double t_end_ = 0;
  long rows_ = 0;
  // Per-feature health and the robot's holds.
  struct LossSpan {
    double from, to;
    std::string cause;
  };
  struct FeatureLog {
    long cycles[5] = {0, 0, 0, 0, 0};  // per FeatureState
    long losses = 0;
    bool served = true;
    double since = 0;
    std::string cause;
    std::vector<LossSpan> spans;  // closed spans
  };
  std::vector<FeatureLog> features_;
  long held_ = 0, ramping_ = 0;
  double held_since_ = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::pair<double, double>> held_spans_;
  std::vector<std::pair<double, std::string>> divergence_;  // estimate restarts: time, cause
};

}  // namespace itasc
