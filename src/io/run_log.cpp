#include "itasc/io/run_log.hpp"

#include "itasc/task/feature_kind.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "itasc/error.hpp"

namespace itasc {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return kNaN;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))) -
                                                   (p > 0 ? 1 : 0));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}
}  // namespace

bool RunLog::isAngle(const Task& task, int i) {
  for (const auto& o : task.objects)
    for (int k = 0; k < o.chain.size(); ++k)
      if (o.chain[k].coordinate == i) return o.chain[k].type == MotionType::Revolute;
  return false;
}

RunLog::RunLog(const Simulator& sim, const std::string& dir, bool write_csv, SummaryOptions opt)
    : sim_(sim), dir_(dir), csv_(write_csv), opt_(opt), decimator_(sim.options().log_rate) {
  const Task& t = sim.task();
  tracking_.resize(static_cast<std::size_t>(t.numConstraints()));
  served_tracking_.resize(static_cast<std::size_t>(t.numConstraints()));
  features_.resize(static_cast<std::size_t>(t.numFeatures()));
  // Constraints on a laser's surface coordinates (x, y on a plane; x, alpha on a cylinder)
  // are also checked against the true spot.
  for (int i = 0; i < t.numConstraints(); ++i) {
    const auto& c = t.constraints[static_cast<std::size_t>(i)];
    const bool on_surface = c.output.kind == Output::Kind::Feature &&
                            t.features[static_cast<std::size_t>(c.output.feature)].kind->surfaceScale(
                                t.features[static_cast<std::size_t>(c.output.feature)], c.output.coordinate) > 0;
    spot_constraint_feature_.push_back(on_surface ? c.output.feature : -1);
    spot_constraint_coord_.push_back(on_surface ? c.output.coordinate : -1);
  }
  spot_tracking_.resize(static_cast<std::size_t>(t.numConstraints()));
  const auto est = t.estimatedIndices();
  enter_time_.assign(est.size(), kNaN);
  for (std::size_t k = 0; k < est.size(); ++k)
    initial_.push_back(sim.controller().estimator()->mean()[static_cast<Eigen::Index>(k)]);
  last_error_.assign(est.size(), kNaN);
  if (!csv_) return;
  file_ = !dir_.empty();  // else the rows go to the value sink only (setValueSink)
  if (file_) {
    std::error_code ec;
    std::filesystem::create_directories(dir_, ec);
    if (ec) throw ConfigError(dir_ + ": cannot create the output directory: " + ec.message());
    buffer_.resize(1 << 16);
    out_.rdbuf()->pubsetbuf(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
    out_.open(dir_ + "/log.csv.partial", std::ios::binary | std::ios::trunc);
    if (!out_) throw ConfigError(dir_ + "/log.csv.partial: cannot open for writing");
  }
  std::string h = "t";
  for (const auto& j : t.robot.joints()) h += ",q_" + j.name;
  for (const auto& j : t.robot.joints()) h += ",qdot_" + j.name;
  for (const auto& c : t.constraints) h += ",y_" + c.name;
  for (const auto& c : t.constraints) h += ",yd_" + c.name;
  for (const auto& f : t.features)
    for (const auto& c : f.coordinate_names) h += ",chif_" + f.name + "_" + c;
  for (int f : sim.laserFeatures()) {
    const auto& fe = t.features[static_cast<std::size_t>(f)];
    h += ",spot_" + fe.name + "_x,spot_" + fe.name + "_y,spot_" + fe.name + "_z";
    h += ",spotsurf_" + fe.name + "_" + fe.coordinate_names[0] + ",spotsurf_" + fe.name + "_" + fe.coordinate_names[1];
  }
  for (const auto& m : t.measurements) h += ",z_" + m.name;
  for (const auto& u : t.uncertainty) h += ",est_" + u.name + ",sigma_" + u.name + ",true_" + u.name;
  for (const auto& c : t.constraints) has_bounds_ = has_bounds_ || c.inequality;
  h += has_bounds_ ? ",nees,task_scale,saturated,bounds_active,health,held" : ",nees,task_scale,saturated,health,held";
  for (const auto& f : t.features) h += ",health_" + f.name;
  h += "\n";
  if (file_) out_ << h;
  header_ = h;
  line_.reserve(1 << 14);
}

void RunLog::putRaw(const char* s) {
  while (*s) line_.push_back(*s++);
}

void RunLog::put(double v) {
  if (values_) values_->push_back(std::isfinite(v) ? v : kNaN);
  if (!file_) return;
  line_.push_back(',');
  if (!std::isfinite(v)) return;  // an empty field: no value
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  line_.insert(line_.end(), buf, r.ptr);
}

void RunLog::record(const StepRecord& r) {
  const Task& t = sim_.task();
  const Controller& ctl = sim_.controller();
  const bool after = r.t >= opt_.transient;
  ++rows_;
  t_end_ = r.t;
  ++health_[static_cast<int>(r.status.health)];
  damped_ += r.status.solver.damped;
  scaled_ += r.status.solver.scaled;
  inequality_active_ += r.status.solver.inequalities_active > 0;
  active_set_ += r.status.solver.active_set_levels > 0;
  box_path_ += r.status.solver.box_path;
  level_not_achieved_ += r.status.solver.level_not_achieved;
  loop_degraded_ += r.status.worst_loop == LoopStatus::NearSingular || r.status.worst_loop == LoopStatus::NotConverged;
  loop_failed_ += isFailure(r.status.worst_loop);
  invalid_input_ += r.status.invalid_input;
  watchdog_ += r.status.watchdog;
  joint_limited_ += r.status.joint_limited;
  bad_reference_ += r.status.bad_references > 0;
  est_used_ += r.status.estimator.used;
  est_skipped_ += r.status.estimator.skipped;
  est_gated_ += r.status.estimator.gated;
  est_rejected_ += r.status.estimator.update_rejected;
  est_lockouts_ += r.status.estimator.lockout_recoveries;
  est_spread_reductions_ += r.status.estimator.spread_reductions;
  est_sigma_failed_ += r.status.estimator.sigma_points_failed;
  if (r.status.estimator.handed_over) est_hand_over_time_ = r.t;
  if (r.status.estimator.ess > 0) {
    ++est_updates_;
    est_ess_sum_ += r.status.estimator.ess;
    est_ess_min_ = std::min(est_ess_min_, r.status.estimator.ess);
    est_resampled_ += r.status.estimator.resampled;
    if (r.status.estimator.used > 0) {
      est_tempering_sum_ += r.status.estimator.tempering;
      ++est_tempering_count_;
      est_tempered_ += r.status.estimator.tempering < 1.0 - 1e-12;
    }
  }
  if (r.status.estimator.hypotheses > 0) est_hypotheses_last_ = r.status.estimator.hypotheses;
  step_times_.push_back(r.step_seconds);
  held_ += r.status.held;
  if (r.status.estimator.divergence != 0 && divergence_.size() < 1000)
    divergence_.emplace_back(r.t, toString(static_cast<DivergenceCause>(r.status.estimator.divergence)));
  ramping_ += r.status.ramping;
  if (r.status.held) {
    if (!std::isfinite(held_since_)) held_since_ = r.t;
  } else if (std::isfinite(held_since_)) {
    held_spans_.emplace_back(held_since_, r.t);
    held_since_ = kNaN;
  }
  for (int f = 0; f < t.numFeatures(); ++f) {
    FeatureLog& fl = features_[static_cast<std::size_t>(f)];
    const FeatureState s = ctl.health().state(f);
    ++fl.cycles[static_cast<int>(s)];
    const bool served = isServed(s);
    if (!served && fl.served) {  // a loss starts
      ++fl.losses;
      fl.since = r.t;
      fl.cause = ctl.health().cause(f) == LossCause::Loop ? std::string("loop ") + toString(ctl.health().lostStatus(f))
                                                           : std::string(toString(ctl.health().cause(f)));
    } else if (served && !fl.served) {
      fl.spans.push_back({fl.since, r.t, fl.cause});
    }
    fl.served = served;
  }

  for (int i = 0; i < t.numConstraints(); ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    tracking_[k].add(ctl.yd()[i] - ctl.y()[i], after);
    // The same over the cycles the constraint's row is served (FeatureHealth::servedRows: a
    // joint's always, a feature's while it is served); a lost feature's y is the model's.
    if (ctl.health().servedRows()[k]) served_tracking_[k].add(ctl.yd()[i] - ctl.y()[i], after);
    const int f = spot_constraint_feature_[k];
    if (f >= 0) {
      const double s = (*r.spot_surface)[static_cast<std::size_t>(f)][spot_constraint_coord_[k]];
      double e = ctl.yd()[i] - s;
      // As a length on the surface (m): an angle about a cylinder's axis as its arc.
      const VirtualKinematicChain& fe = t.features[static_cast<std::size_t>(f)];
      e *= fe.kind->surfaceScale(fe, spot_constraint_coord_[k]);
      if (std::isfinite(e)) spot_tracking_[k].add(e, after);
    }
  }
  // Estimation: convergence times and NEES against the truth.
  const auto& est = ctl.estimatedIndices();
  if (!est.empty() && r.status.estimator.used > 0 && r.status.estimator.unobservable != unobservable_) {
    unobservable_ = r.status.estimator.unobservable;
    char buf[64];
    std::snprintf(buf, sizeof buf, "t = %.3f s: ", r.t);
    std::string w = buf;
    if (unobservable_ == 0) {
      w += "the readings see every estimated coordinate again";
    } else {
      int count = 0;
      const Eigen::MatrixXd& dirs = ctl.estimator()->unseenDirections(count);
      w += "the readings of the last " + std::to_string(t.estimator.observability_window) +
           " s carry no information about";
      for (int c = 0; c < count; ++c) {
        w += c == 0 ? " " : "; ";
        bool first = true;
        for (std::size_t k = 0; k < est.size(); ++k) {
          const double v = dirs(static_cast<Eigen::Index>(k), c);
          if (std::abs(v) < 0.05) continue;
          std::snprintf(buf, sizeof buf, "%s%.2f ", first ? (v < 0 ? "-" : "") : (v < 0 ? " - " : " + "), std::abs(v));
          w += buf + t.uncertainty[static_cast<std::size_t>(est[k])].name;
          first = false;
        }
      }
      w += ": those combinations keep their estimate and their variance grows by the fading factor";
    }
    warnings_.push_back(w);
  }
  double nees = kNaN;
  if (!est.empty()) {
    const Estimator* e = ctl.estimator();
    Eigen::VectorXd err(static_cast<Eigen::Index>(est.size()));
    for (std::size_t k = 0; k < est.size(); ++k) {
      err[static_cast<Eigen::Index>(k)] = e->mean()[static_cast<Eigen::Index>(k)] - (*r.chiu_true)[est[k]];
      const double tol = isAngle(t, est[k]) ? opt_.angle_tolerance : opt_.length_tolerance;
      const double a = std::abs(err[static_cast<Eigen::Index>(k)]);
      last_error_[k] = err[static_cast<Eigen::Index>(k)];
      if (a <= tol) {
        if (!std::isfinite(enter_time_[k])) enter_time_[k] = r.t;
      } else {
        enter_time_[k] = kNaN;
      }
    }
    nees = err.dot(e->covariance().ldlt().solve(err));
    nees_.push_back(nees);
  }
  wrote_row_ = false;
  if (!csv_ || !decimator_.keep(r.t)) return;
  wrote_row_ = true;

  line_.clear();
  {
    char buf[32];
    const auto res = std::to_chars(buf, buf + sizeof buf, r.t);
    if (values_) values_->push_back(r.t);
    line_.insert(line_.end(), buf, res.ptr);
  }
  for (int i = 0; i < t.numJoints(); ++i) put((*r.q)[i]);
  for (int i = 0; i < t.numJoints(); ++i) put((*r.qdot)[i]);
  for (int i = 0; i < t.numConstraints(); ++i) put(ctl.y()[i]);
  for (int i = 0; i < t.numConstraints(); ++i) put(ctl.yd()[i]);
  for (int f = 0; f < t.numFeatures(); ++f)
    for (int c = 0; c < 6; ++c) put(ctl.chif(f)[c]);
  for (int f : sim_.laserFeatures()) {
    for (int c = 0; c < 3; ++c) put((*r.spot)[static_cast<std::size_t>(f)][c]);
    for (int c = 0; c < 2; ++c) put((*r.spot_surface)[static_cast<std::size_t>(f)][c]);
  }
  for (Eigen::Index j = 0; j < r.z->size(); ++j) put((*r.z)[j]);
  for (int i = 0; i < t.numUncertain(); ++i) {
    put(ctl.chiu()[i]);
    double sigma = 0;
    for (std::size_t k = 0; k < est.size(); ++k)
      if (est[k] == i) sigma = std::sqrt(ctl.estimator()->covariance()(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k)));
    put(sigma);
    put((*r.chiu_true)[i]);
  }
  put(nees);
  // The velocity solver's smallest task scale (1: every level served in full) and the joints
  // it held at a bound.
  put(r.status.solver.scaled ? r.status.solver.scale : 1.0);
  put(static_cast<double>(r.status.solver.saturated));
  if (has_bounds_) put(static_cast<double>(r.status.solver.inequalities_active));
  line_.push_back(',');
  line_.push_back(static_cast<char>('0' + static_cast<int>(r.status.health)));
  if (values_) values_->push_back(static_cast<double>(r.status.health));
  putRaw(r.status.held ? ",1" : ",0");
  if (values_) values_->push_back(r.status.held ? 1.0 : 0.0);
  // A feature's state as its name in the file; to the value sink as its FeatureState index
  // (0 ok, 1 degraded, 2 dropped, 3 re-acquiring, 4 held).
  for (int f = 0; f < t.numFeatures(); ++f) {
    line_.push_back(',');
    putRaw(toString(ctl.health().state(f)));
    if (values_) values_->push_back(static_cast<double>(static_cast<int>(ctl.health().state(f))));
  }
  line_.push_back('\n');
  if (file_) out_.write(line_.data(), static_cast<std::streamsize>(line_.size()));
}

std::string RunLog::summaryJson(const std::string& task_path) const {
  using nlohmann::json;
  const Task& t = sim_.task();
  const Simulator& sim = sim_;
  const Controller& ctl = sim.controller();
  json j;
  j["task"] = task_path;
  j["duration_s"] = t_end_;
  j["dt_s"] = sim_.options().dt;
  j["cycles"] = rows_;
  j["seed"] = sim_.options().seed;
  json tr = json::object();
  for (int i = 0; i < t.numConstraints(); ++i) {
    const auto& s = tracking_[static_cast<std::size_t>(i)];
    json c;
    c["output"] = t.outputName(t.constraints[static_cast<std::size_t>(i)].output);
    c["priority"] = t.constraints[static_cast<std::size_t>(i)].priority;
    c["rms"] = s.n ? std::sqrt(s.sum2 / static_cast<double>(s.n)) : 0.0;
    c["max"] = s.max;
    c["rms_after_transient"] = s.n_after ? std::sqrt(s.sum2_after / static_cast<double>(s.n_after)) : 0.0;
    c["max_after_transient"] = s.max_after;
    const auto& sv = served_tracking_[static_cast<std::size_t>(i)];
    c["served_rms_after_transient"] = sv.n_after ? std::sqrt(sv.sum2_after / static_cast<double>(sv.n_after)) : 0.0;
    c["served_max_after_transient"] = sv.max_after;
    c["served_cycles_after_transient"] = sv.n_after;
    const auto& sp = spot_tracking_[static_cast<std::size_t>(i)];
    if (spot_constraint_feature_[static_cast<std::size_t>(i)] >= 0) {
      c["true_spot_rms_m"] = sp.n ? std::sqrt(sp.sum2 / static_cast<double>(sp.n)) : 0.0;
      c["true_spot_rms_after_transient_m"] = sp.n_after ? std::sqrt(sp.sum2_after / static_cast<double>(sp.n_after)) : 0.0;
      c["true_spot_max_after_transient_m"] = sp.max_after;
      c["true_spot_samples"] = sp.n;
    }
    tr[t.constraints[static_cast<std::size_t>(i)].name] = c;
  }
  j["tracking"] = tr;
  j["transient_s"] = opt_.transient;
  j["status_counts"] = {{"ok", health_[0]}, {"degraded", health_[1]}, {"failed", health_[2]},
                        {"damped", damped_}, {"task_scaled", scaled_}, {"level_not_achieved", level_not_achieved_},
                        {"loop_degraded", loop_degraded_}, {"loop_failed", loop_failed_},
                        {"invalid_input", invalid_input_}, {"watchdog", watchdog_}, {"joint_limited", joint_limited_},
                        {"held", held_}, {"ramping", ramping_}, {"active_set", active_set_}, {"box_path", box_path_}};
  if (has_bounds_) j["status_counts"]["inequality_active"] = inequality_active_;
  if (bad_reference_ > 0) j["status_counts"]["bad_reference"] = bad_reference_;  // a trajectory callback failed
  // Per feature: cycles in each state, and every span it was not served (docs/design.md "When
  // a loop breaks"); an open span ends at the run's end.
  json feats = json::object();
  for (int f = 0; f < t.numFeatures(); ++f) {
    const FeatureLog& fl = features_[static_cast<std::size_t>(f)];
    json c;
    for (int s = 0; s < 5; ++s) c["cycles"][toString(static_cast<FeatureState>(s))] = fl.cycles[s];
    c["losses"] = fl.losses;
    json spans = json::array();
    long reacquired = 0;
    double longest = 0;
    auto add = [&](const LossSpan& sp, bool open) {
      spans.push_back({{"from_s", sp.from}, {"to_s", sp.to}, {"cause", sp.cause}, {"open", open}});
      longest = std::max(longest, sp.to - sp.from);
    };
    for (const LossSpan& sp : fl.spans) {
      add(sp, false);
      ++reacquired;
    }
    if (!fl.served) add({fl.since, t_end_, fl.cause}, true);
    c["reacquired"] = reacquired;
    c["longest_loss_s"] = longest;
    c["lost_spans"] = spans;
    feats[t.features[static_cast<std::size_t>(f)].name] = c;
  }
  j["features"] = feats;
  json hs = json::array();
  for (const auto& [a, b] : held_spans_) hs.push_back({a, b});
  if (std::isfinite(held_since_)) hs.push_back({held_since_, t_end_});
  j["held_spans_s"] = hs;
  const auto& est = ctl.estimatedIndices();
  if (!est.empty()) {
    json e = json::object();
    for (std::size_t k = 0; k < est.size(); ++k) {
      const auto& u = t.uncertainty[static_cast<std::size_t>(est[k])];
      const bool angle = isAngle(t, est[k]);
      json c;
      c["unit"] = angle ? "rad" : "m";
      c["initial"] = initial_[k];
      c["true_final"] = sim.trueChiu()[est[k]];
      c["final"] = ctl.estimator()->mean()[static_cast<Eigen::Index>(k)];
      c["final_error"] = last_error_[k];
      c["final_sigma"] = std::sqrt(ctl.estimator()->covariance()(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k)));
      c["tolerance"] = angle ? opt_.angle_tolerance : opt_.length_tolerance;
      c["converged_at_s"] = std::isfinite(enter_time_[k]) ? json(enter_time_[k]) : json(nullptr);
      e[u.name] = c;
    }
    j["estimation"] = e;
    double mean = 0;
    for (double v : nees_) mean += v;
    if (!nees_.empty()) mean /= static_cast<double>(nees_.size());
    std::vector<double> after;
    for (std::size_t k = 0; k < nees_.size(); ++k)
      if (static_cast<double>(k) * sim_.options().dt >= opt_.transient) after.push_back(nees_[k]);
    j["nees"] = {{"dimension", est.size()}, {"mean", mean}, {"median_after_transient", percentile(after, 0.5)}};
    j["observability_warnings"] = warnings_;
    j["measurements"] = {{"used", est_used_}, {"skipped", est_skipped_}, {"gated", est_gated_},
                         {"updates_rejected", est_rejected_}, {"gate_lockout_recoveries", est_lockouts_}};
    j["estimator_type"] = ctl.estimator()->name();
    // Recoveries of the estimate (DivergenceMonitor): when, and what detected the divergence.
    json rec = json::array();
    for (const auto& [when, cause] : divergence_) rec.push_back({{"t_s", when}, {"cause", cause}});
    j["estimate_recoveries"] = {{"count", divergence_.size()}, {"events", rec}};
    if (t.estimator.type == EstimatorOptions::Type::Ukf) {
      j["measurements"]["sigma_point_spread_reductions"] = est_spread_reductions_;
      j["measurements"]["sigma_point_sets_failed"] = est_sigma_failed_;
    }
    if (est_updates_ > 0)  // a particle filter: its effective sample size and tempering
      j["particles"] = {{"ess_mean", est_ess_sum_ / static_cast<double>(est_updates_)},
                        {"ess_min", est_ess_min_},
                        {"resampling_steps", est_resampled_},
                        {"cycles_tempered", est_tempered_},
                        {"tempering_mean", est_tempering_count_ > 0 ? est_tempering_sum_ / static_cast<double>(est_tempering_count_) : 0.0}};
    if (est_hypotheses_last_ > 0) j["hypotheses_alive"] = est_hypotheses_last_;
    if (t.estimator.hand_over) j["hand_over_time"] = est_hand_over_time_;
  }
  json st;
  st["median_us"] = percentile(step_times_, 0.5) * 1e6;
  st["p99_us"] = percentile(step_times_, 0.99) * 1e6;
  st["p999_us"] = percentile(step_times_, 0.999) * 1e6;
  st["max_us"] = step_times_.empty() ? 0.0 : *std::max_element(step_times_.begin(), step_times_.end()) * 1e6;
  j["step_time"] = st;
  return j.dump(2);
}

std::vector<std::string> RunLog::serviceWarnings(double warn_fraction) const {
  std::vector<std::string> out;
  if (rows_ == 0) return out;
  const Task& t = sim_.task();
  char buf[96];
  // "1.234-2.345 s (loop no_solution), ..." for at most 5 spans, then a count. A span runs
  // from its first cycle to the first cycle served again; an open one (`open`: the last span)
  // to the run's last row, as in summary.json.
  auto spansText = [&](const std::vector<LossSpan>& spans, bool open) {
    std::string w;
    for (std::size_t k = 0; k < spans.size() && k < 5; ++k) {
      std::snprintf(buf, sizeof buf, "%s%.3f-%.3f s", k ? ", " : "", spans[k].from, spans[k].to);
      w += buf;
      const bool last_open = open && k + 1 == spans.size();
      std::string note = spans[k].cause;
      if (last_open) note += note.empty() ? "to the end" : ", to the end";
      if (!note.empty()) w += " (" + note + ")";
    }
    if (spans.size() > 5) w += ", and " + std::to_string(spans.size() - 5) + " more" + (open ? ", the last to the end" : "");
    return w;
  };
  for (int f = 0; f < t.numFeatures(); ++f) {
    const FeatureLog& fl = features_[static_cast<std::size_t>(f)];
    const long lost = fl.cycles[2] + fl.cycles[3] + fl.cycles[4];
    const double frac = static_cast<double>(lost) / static_cast<double>(rows_);
    if (!(frac > warn_fraction)) continue;
    std::vector<LossSpan> spans = fl.spans;
    if (!fl.served) spans.push_back({fl.since, t_end_, fl.cause});
    std::snprintf(buf, sizeof buf, "%.1f%% of the cycles (%ld dropped, %ld re-acquiring, %ld held): ", 100.0 * frac,
                  fl.cycles[2], fl.cycles[3], fl.cycles[4]);
    std::string w = "feature '" + t.features[static_cast<std::size_t>(f)].name + "' was not served in " + buf;
    w += spansText(spans, !fl.served);
    out.push_back(w);
  }
  if (heldFraction() > warn_fraction) {
    std::vector<LossSpan> spans;
    for (const auto& [a, b] : held_spans_) spans.push_back({a, b, ""});
    if (std::isfinite(held_since_)) spans.push_back({held_since_, t_end_, ""});
    std::snprintf(buf, sizeof buf, "the robot held in %.1f%% of the cycles: ", 100.0 * heldFraction());
    std::string w = buf;
    w += spansText(spans, std::isfinite(held_since_));
    out.push_back(w);
  }
  return out;
}

bool RunLog::allConverged() const {
  for (double t : enter_time_)
    if (!std::isfinite(t)) return false;
  return true;
}

double RunLog::convergenceTime() const {
  double worst = 0.0;
  for (double t : enter_time_) {
    if (!std::isfinite(t)) return kNaN;
    worst = std::max(worst, t);
  }
  return worst;
}

std::string RunLog::finish(const std::string& task_path) {
  const std::string s = summaryJson(task_path);
  if (!csv_ || !file_) return s;
  out_.close();
  if (!out_) throw ConfigError(dir_ + "/log.csv.partial: write failed");
  {
    std::ofstream js(dir_ + "/summary.json.partial", std::ios::binary | std::ios::trunc);
    js << s << "\n";
    if (!js) throw ConfigError(dir_ + "/summary.json.partial: write failed");
  }
  std::filesystem::rename(dir_ + "/log.csv.partial", dir_ + "/log.csv");
  std::filesystem::rename(dir_ + "/summary.json.partial", dir_ + "/summary.json");
  return s;
}

}  // namespace itasc
