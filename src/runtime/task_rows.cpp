#include "itasc/runtime/task_rows.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "itasc/task/feature_kind.hpp"

namespace itasc {

double derivedOutputValue(const Task& task, const Output& o, const Vector6& chif, Vector6& gradient) {
  const VirtualKinematicChain& f = task.features[static_cast<std::size_t>(o.feature)];
  double v = 0.0;
  f.kind->derivedOutput(f, o.derived, chif, v, gradient);
  return v;
}

TaskRows::TaskRows(const Task& task) : task_(task) {
  const int m = task_.numConstraints();
  constrained_.assign(static_cast<std::size_t>(task_.numFeatures()), 0);
  for (const Constraint& c : task_.constraints) {
    if (c.output.kind == Output::Kind::Feature)
      constrained_[static_cast<std::size_t>(c.output.feature)] |= static_cast<std::uint8_t>(1u << c.output.coordinate);
    if (c.output.kind == Output::Kind::Derived)  // the rows of M_q, M_u that its row combines
      constrained_[static_cast<std::size_t>(c.output.feature)] |=
          task_.features[static_cast<std::size_t>(c.output.feature)].kind->derivedInputs(c.output.derived);
  }
  active_.assign(static_cast<std::size_t>(m), 1);
  for (const Constraint& c : task_.constraints) gain_.push_back(c.gain);
  held_.assign(static_cast<std::size_t>(m), 0);
  held_value_.assign(static_cast<std::size_t>(m), 0.0);
  rejoin_offset_.assign(static_cast<std::size_t>(m), 0.0);
  rejoin_from_.assign(static_cast<std::size_t>(m), 0.0);
  rejoin_time_.assign(static_cast<std::size_t>(m), 1.0);
  callback_.assign(static_cast<std::size_t>(m), TrajectoryCallback{});
  cb_t_.assign(static_cast<std::size_t>(m), std::numeric_limits<double>::quiet_NaN());
  cb_yd_.assign(static_cast<std::size_t>(m), 0.0);
  cb_yd_dot_.assign(static_cast<std::size_t>(m), 0.0);
  cb_good_.assign(static_cast<std::size_t>(m), 0);
  cb_failed_.assign(static_cast<std::size_t>(m), 0);
  A_.setZero(m, task_.numJoints());
  b_.setZero(m);
  y_.setZero(m);
  yd_.setZero(m);
  row_lo_.setConstant(m, -std::numeric_limits<double>::infinity());
  row_hi_.setConstant(m, std::numeric_limits<double>::infinity());
}

bool TaskRows::holdTarget(int row, double value) {
  if (row < 0 || row >= task_.numConstraints() || !std::isfinite(value)) return false;
  held_[static_cast<std::size_t>(row)] = 1;
  held_value_[static_cast<std::size_t>(row)] = value;
  return true;
}

bool TaskRows::releaseTarget(int row) {
  if (row < 0 || row >= task_.numConstraints()) return false;
  held_[static_cast<std::size_t>(row)] = 0;
  return true;
}

bool TaskRows::setGain(int row, double gain) {
  if (row < 0 || row >= task_.numConstraints() || !(gain >= 0) || !std::isfinite(gain)) return false;
  if (task_.constraints[static_cast<std::size_t>(row)].inequality && !(gain > 0)) return false;  // a damper needs K > 0
  gain_[static_cast<std::size_t>(row)] = gain;
  return true;
}

bool TaskRows::setTrajectory(int row, TrajectoryCallback trajectory) {
  if (row < 0 || row >= task_.numConstraints() || task_.constraints[static_cast<std::size_t>(row)].inequality) return false;
  const std::size_t k = static_cast<std::size_t>(row);
  callback_[k] = trajectory;
  cb_t_[k] = std::numeric_limits<double>::quiet_NaN();  // evaluate at the next cycle
  cb_good_[k] = 0;
  cb_failed_[k] = 0;
  return true;
}

int TaskRows::badReferences() const {
  int n = 0;
  for (std::size_t k = 0; k < callback_.size(); ++k) n += callback_[k] && cb_failed_[k];
  return n;
}

void TaskRows::rejoin(int row, double t, double offset, double duration) {
  const std::size_t k = static_cast<std::size_t>(row);
  rejoin_offset_[k] = std::isfinite(offset) && duration > 0 ? offset : 0.0;
  rejoin_from_[k] = t;
  rejoin_time_[k] = duration;
}

void TaskRows::target(int i, double t, double& yd, double& yd_dot) const {
  const std::size_t k = static_cast<std::size_t>(i);
  if (held_[k]) {
    yd = held_value_[k];
    yd_dot = 0.0;
  } else if (callback_[k]) {
    if (!(t == cb_t_[k])) {  // once per distinct t
      double v = 0, v_dot = 0;
      const bool ok = callback_[k](t, v, v_dot) && std::isfinite(v) && std::isfinite(v_dot);
      cb_t_[k] = t;
      cb_failed_[k] = ok ? 0 : 1;
      if (ok) {
        cb_yd_[k] = v;
        cb_yd_dot_[k] = v_dot;
        cb_good_[k] = 1;
      } else if (cb_good_[k]) {  // the last good target, held
        cb_yd_dot_[k] = 0.0;
      } else {  // before any good one: the task file's trajectory
        task_.constraints[k].trajectory.evaluate(t, cb_yd_[k], cb_yd_dot_[k]);
      }
    }
    yd = cb_yd_[k];
    yd_dot = cb_yd_dot_[k];
  } else {
    task_.constraints[k].trajectory.evaluate(t, yd, yd_dot);
  }
  // The rejoin: y_d - (1 - S(s)) offset, s = (t - t_r) / T, with S the quintic smoothstep
  // 10 s^3 - 15 s^4 + 6 s^5 (S' = S'' = 0 at both ends: no step in ydot_d as it starts or ends).
  if (rejoin_offset_[k] != 0.0) {
    const double T = rejoin_time_[k], s = (t - rejoin_from_[k]) / T;
    if (s >= 0 && s < 1) {
      const double S = s * s * s * (10 - 15 * s + 6 * s * s), dS = 30 * s * s * (1 - s) * (1 - s) / T;
      yd -= (1 - S) * rejoin_offset_[k];
      yd_dot += dS * rejoin_offset_[k];
    }
  }
}

void TaskRows::outputs(double t, const Eigen::VectorXd& q, const std::vector<LoopData>& loops) {
  for (int i = 0; i < task_.numConstraints(); ++i) {
    const Constraint& c = task_.constraints[static_cast<std::size_t>(i)];
    double yd_dot = 0;
    if (!c.inequality) target(i, t, yd_[i], yd_dot);
    if (c.output.kind == Output::Kind::Feature) {
      y_[i] = loops[static_cast<std::size_t>(c.output.feature)].chif[c.output.coordinate];
    } else if (c.output.kind == Output::Kind::Derived) {
      Vector6 g;
      y_[i] = derivedOutputValue(task_, c.output, loops[static_cast<std::size_t>(c.output.feature)].chif, g);
    } else {
      y_[i] = q[c.output.joint];
    }
    if (c.inequality) yd_[i] = std::clamp(y_[i], c.lower, c.upper);
  }
}

void TaskRows::assemble(double t, const Eigen::VectorXd& q, const std::vector<LoopData>& loops,
                        const Eigen::VectorXd& chiu_dot) {
  for (int i = 0; i < task_.numConstraints(); ++i) {
    const Constraint& c = task_.constraints[static_cast<std::size_t>(i)];
    double yd = 0, yd_dot = 0;
    if (!c.inequality) target(i, t, yd, yd_dot);
    double bu = 0;
    if (c.output.kind == Output::Kind::Feature) {
      const LoopData& L = loops[static_cast<std::size_t>(c.output.feature)];
      y_[i] = L.chif[c.output.coordinate];
      A_.row(i) = L.Mq.row(c.output.coordinate);            // A = -C_f J_f^-1 J_q = C_f J_vkc^-1 J_q
      // B chiudot, B = C_f J_f^-1 J_u (no uncertainty coordinates: M_u has no columns, and a row
      // of its null data would be pointer arithmetic on null)
      if (L.Mu.cols() > 0) bu = -L.Mu.row(c.output.coordinate).dot(chiu_dot);
    } else if (c.output.kind == Output::Kind::Derived) {
      // y = h(chi_f): A = (dh/dchi_f)^T M_q, B chiudot = -(dh/dchi_f)^T M_u chiudot, over the
      // coordinates h reads (the only rows of M_q, M_u computed for it).
      const LoopData& L = loops[static_cast<std::size_t>(c.output.feature)];
      Vector6 g;
      y_[i] = derivedOutputValue(task_, c.output, L.chif, g);
      const std::uint8_t reads =
          task_.features[static_cast<std::size_t>(c.output.feature)].kind->derivedInputs(c.output.derived);
      A_.row(i).setZero();
      for (int k = 0; k < 6; ++k) {
        if (!(reads & (1u << k)) || g[k] == 0.0) continue;
        A_.row(i) += g[k] * L.Mq.row(k);
        if (L.Mu.cols() > 0) bu -= g[k] * L.Mu.row(k).dot(chiu_dot);
      }
    } else {
      y_[i] = q[c.output.joint];
      A_.row(i).setZero();
      A_(i, c.output.joint) = 1.0;
    }
    if (c.inequality) {  // the velocity damper (an infinite bound stays infinite: K > 0)
      const double K = gain_[static_cast<std::size_t>(i)];
      yd_[i] = std::clamp(y_[i], c.lower, c.upper);
      b_[i] = bu;
      row_lo_[i] = K * (c.lower - y_[i]) + bu;
      row_hi_[i] = K * (c.upper - y_[i]) + bu;
      continue;
    }
    yd_[i] = yd;
    b_[i] = yd_dot + gain_[static_cast<std::size_t>(i)] * (yd - y_[i]) + bu;
  }
}

}  // namespace itasc
