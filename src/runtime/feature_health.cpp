#include "itasc/runtime/feature_health.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace itasc {

const char* toString(FeatureState s) {
  switch (s) {
    case FeatureState::Ok: return "ok";
    case FeatureState::Degraded: return "degraded";
    case FeatureState::Dropped: return "dropped";
    case FeatureState::Reacquiring: return "re-acquiring";
    case FeatureState::Held: return "held";
  }
  return "?";
}

const char* toString(LossCause c) {
  switch (c) {
    case LossCause::None: return "none";
    case LossCause::Loop: return "loop";
    case LossCause::BehindSensor: return "behind_sensor";
    case LossCause::Watchdog: return "watchdog";
    case LossCause::RobotHeld: return "robot_held";
  }
  return "?";
}

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRecoveryGain = 10.0;  // 1/s, for a primary row whose constraint has gain 0
}  // namespace

FeatureHealth::FeatureHealth(const Task& task) : task_(task) {
  const std::size_t nf = static_cast<std::size_t>(task_.numFeatures());
  state_.assign(nf, FeatureState::Ok);
  cause_.assign(nf, LossCause::None);
  lost_status_.assign(nf, LoopStatus::Converged);
  closed_since_.assign(nf, kNaN);
  rows_of_.assign(nf, {});
  primary_row_.assign(nf, -1);
  for (int i = 0; i < task_.numConstraints(); ++i) {
    const Constraint& c = task_.constraints[static_cast<std::size_t>(i)];
    if (c.output.kind == Output::Kind::Joint) continue;
    const std::size_t f = static_cast<std::size_t>(c.output.feature);
    rows_of_[f].push_back(i);  // a derived output's row too: it leaves with its feature
    // A bound, or a derived output, is never the row a recovery output replaces.
    if (c.inequality || c.output.kind == Output::Kind::Derived) continue;
    // The first row at the feature's highest priority (1 is the highest).
    const int p = primary_row_[f];
    if (p < 0 || c.priority < task_.constraints[static_cast<std::size_t>(p)].priority) primary_row_[f] = i;
  }
  readable_.assign(nf, 1);
  required_.assign(nf, 0);
  for (int f : task_.runtime.required) required_[static_cast<std::size_t>(f)] = 1;
  timeout_drop_.assign(nf, 0);
  timeout_degrade_.assign(nf, 0);
  masked_.assign(nf, 0);
  recovering_.assign(nf, 0);
  served_rows_.assign(static_cast<std::size_t>(task_.numConstraints()), 1);
  recovery_.assign(nf, RecoveryOutput{});
  jq_.setZero(6, task_.numJoints());
  ju_.setZero(6, task_.numUncertain());
  aq_.setZero(task_.numJoints());
  au_.setZero(task_.numUncertain());
}

bool FeatureHealth::closed(const LoopSet& loops, int f) const {
  return !isFailure(loops.status(f)) && !spotBehindSensor(task_.features[static_cast<std::size_t>(f)], loops.loop(f).chif);
}

void FeatureHealth::beforeCorrection(const LoopSet& loops) {
  for (int f = 0; f < task_.numFeatures(); ++f)
    readable_[static_cast<std::size_t>(f)] = isServed(state_[static_cast<std::size_t>(f)]) ? !isFailure(loops.status(f)) : closed(loops, f);
}

bool FeatureHealth::targetInView(const LoopSet& loops, const TaskRows& rows, int f, double t) {
  const LoopData& L = loops.loop(f);
  target_ = L.chif;
  for (int i : rows_of_[static_cast<std::size_t>(f)]) {
    const Constraint& c = task_.constraints[static_cast<std::size_t>(i)];
    // A bound has no target; a derived output's (a laser's incidence) is not a spot coordinate.
    if (c.inequality || c.output.kind == Output::Kind::Derived) continue;
    double yd = 0, yd_dot = 0;
    rows.desired(i, t, yd, yd_dot);
    target_[task_.constraints[static_cast<std::size_t>(i)].output.coordinate] = yd;
  }
  const VirtualKinematicChain& fe = task_.features[static_cast<std::size_t>(f)];
  return fe.kind->targetInView(fe, L.X_W_O1, L.X_W_O2, target_);
}

void FeatureHealth::update(double t, const LoopSet& loops, TaskRows& rows, const std::uint8_t* timed_out) {
  bool hold = false;
  for (auto& v : timeout_drop_) v = 0;
  for (auto& v : timeout_degrade_) v = 0;
  if (timed_out) {
    for (std::size_t j = 0; j < task_.measurements.size(); ++j) {
      if (!timed_out[j]) continue;
      const Measurement& m = task_.measurements[j];
      const std::size_t f = static_cast<std::size_t>(m.feature);
      switch (m.on_timeout) {
        case TimeoutAction::DropMeasurement: timeout_degrade_[f] = 1; break;
        case TimeoutAction::DropFeature: timeout_drop_[f] = 1; break;
        case TimeoutAction::Hold: hold = true; timeout_degrade_[f] = 1; break;
      }
    }
  }
  lost_count_ = 0;
  for (int f = 0; f < task_.numFeatures(); ++f) {
    const std::size_t k = static_cast<std::size_t>(f);
    const VirtualKinematicChain& fe = task_.features[k];
    const LoopStatus s = loops.status(f);
    // Closed near a singularity where the recovery output applies: lost too (the header).
    const bool grazing = (s == LoopStatus::NearSingular || s == LoopStatus::NotConverged) && primary_row_[k] >= 0 &&
                         fe.kind->recovery(fe, loops.loop(f).X_W_O1, loops.loop(f).X_W_O2, probe_);
    const bool closed_now = closed(loops, f) && !grazing;
    const FeatureState served = s == LoopStatus::Converged && !timeout_degrade_[k] ? FeatureState::Ok : FeatureState::Degraded;
    FeatureState& st = state_[k];
    if (isServed(st)) {
      if (!closed_now) {  // lost: its loop has no physical solution
        cause_[k] = isFailure(s) ? LossCause::Loop : LossCause::BehindSensor;
        lost_status_[k] = s;
        closed_since_[k] = kNaN;
        st = fe.on_loss == LossPolicy::Hold ? FeatureState::Held
                                           : (primary_row_[k] >= 0 ? FeatureState::Reacquiring : FeatureState::Dropped);
      } else if (timeout_drop_[k]) {
        cause_[k] = LossCause::Watchdog;
        st = FeatureState::Dropped;
      } else {
        st = served;
      }
    } else if (cause_[k] == LossCause::Watchdog) {  // back when its readings are
      if (!timeout_drop_[k]) {
        cause_[k] = LossCause::None;
        st = closed_now ? served : FeatureState::Dropped;
        if (!closed_now) cause_[k] = isFailure(s) ? LossCause::Loop : LossCause::BehindSensor;
      }
    } else if (closed_now && !timeout_drop_[k] && targetInView(loops, rows, f, t)) {  // re-entry, with hysteresis
      if (std::isnan(closed_since_[k])) closed_since_[k] = t;
      if (t - closed_since_[k] >= task_.runtime.reacquire_time * (1.0 - 1e-9)) {
        st = served;
        cause_[k] = LossCause::None;
        closed_since_[k] = kNaN;
        // From where the spot is back to the path: over rejoin_time at least, and at most at
        // rejoin_speed along the surface at the quintic's peak (15/8 of its mean speed). L: the
        // spot's distance from its target on the surface (the coordinates with a surface scale).
        auto offset = [&](int i) {
          double yd = 0, yd_dot = 0;
          rows.desired(i, t, yd, yd_dot);
          const Output& o = task_.constraints[static_cast<std::size_t>(i)].output;
          if (o.kind == Output::Kind::Feature) return yd - loops.loop(f).chif[o.coordinate];
          Vector6 g;
          return yd - derivedOutputValue(task_, o, loops.loop(f).chif, g);
        };
        double L2 = 0;
        for (int i : rows_of_[k]) {
          const Constraint& c = task_.constraints[static_cast<std::size_t>(i)];
          // A bound has no path; a derived output does not move the spot along the surface.
          if (c.inequality || c.output.kind == Output::Kind::Derived) continue;
          const double d = offset(i) * fe.kind->surfaceScale(fe, c.output.coordinate);
          if (std::isfinite(d)) L2 += d * d;
        }
        const double T = std::max(task_.runtime.rejoin_time, 1.875 * std::sqrt(L2) / task_.runtime.rejoin_speed);
        for (int i : rows_of_[k])
          if (!task_.constraints[static_cast<std::size_t>(i)].inequality) rows.rejoin(i, t, offset(i), T);
      }
    } else {
      closed_since_[k] = kNaN;
    }
    if (!isServed(st)) ++lost_count_;
    if (st == FeatureState::Held) hold = true;
    if (required_[k] && !isServed(st)) hold = true;
  }
  hold_ = hold;
}

bool FeatureHealth::applyToRows(const RobotData& robot, const LoopSet& loops, const Eigen::VectorXd& chiu_dot,
                                TaskRows& rows) {
  bool changed = false;
  for (int f = 0; f < task_.numFeatures(); ++f) {
    const std::size_t k = static_cast<std::size_t>(f);
    const bool out = !isServed(state_[k]);
    bool rec = false;
    if (state_[k] == FeatureState::Reacquiring || (state_[k] == FeatureState::Dropped && cause_[k] != LossCause::Watchdog &&
                                                   primary_row_[k] >= 0)) {
      RecoveryOutput& r = recovery_[k];
      rec = recoveryRows(task_, f, robot, loops.loop(f), r, jq_, ju_, aq_, au_);
      if (rec) {
        const int i = primary_row_[k];
        const double gain = rows.gain(i) > 0 ? rows.gain(i) : kRecoveryGain;
        // ydot_r = aq.qdot + au.chiudot = K (y_r* - y_r)
        rows.setRow(i, aq_, gain * (r.target - r.value) - au_.dot(chiu_dot));
      }
      state_[k] = rec ? FeatureState::Reacquiring : FeatureState::Dropped;
    }
    if (out != static_cast<bool>(masked_[k]) || rec != static_cast<bool>(recovering_[k])) {
      for (int i : rows_of_[k]) rows.setActive(i, !out);
      if (rec) rows.setActive(primary_row_[k], true);
      changed = true;
    }
    masked_[k] = out;
    recovering_[k] = rec;
    for (int i : rows_of_[k]) served_rows_[static_cast<std::size_t>(i)] = !out;
    if (rec) served_rows_[static_cast<std::size_t>(primary_row_[k])] = 0;
  }
  return changed;
}

}  // namespace itasc
