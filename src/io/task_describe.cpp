#include "itasc/io/task_describe.hpp"

#include "itasc/io/run_log.hpp"
#include "itasc/task/feature_kind.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace itasc {

namespace {
std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
std::string primitives(const PrimitiveChain& c, const std::vector<std::string>& names) {
  std::string s;
  for (int k = 0; k < c.size(); ++k) {
    const Primitive& p = c[k];
    if (!s.empty()) s += " * ";
    if (p.type == MotionType::Fixed) {
      s += "const(p=[" + shortestNumber(p.X_prev_joint.p.x()) + "," + shortestNumber(p.X_prev_joint.p.y()) + "," +
           shortestNumber(p.X_prev_joint.p.z()) + "]" + (p.origin_rotation_is_identity ? "" : ", R") + ")";
    } else {
      const char* axis = p.axis_index == 0 ? "x" : p.axis_index == 1 ? "y" : p.axis_index == 2 ? "z" : "a";
      s += std::string(p.type == MotionType::Revolute ? "R" : "T") + (p.axis_sign < 0 ? "-" : "") + axis + "(" +
           names[static_cast<std::size_t>(p.coordinate)] + ")";
    }
  }
  return s.empty() ? "identity" : s;
}
// A matrix, one row a line, columns aligned, every entry in its shortest round-trip form.
std::string matrixText(const Eigen::MatrixXd& M) {
  std::vector<std::string> cells;
  std::size_t width = 0;
  for (Eigen::Index r = 0; r < M.rows(); ++r)
    for (Eigen::Index c = 0; c < M.cols(); ++c) {
      cells.push_back(shortestNumber(M(r, c) == 0.0 ? 0.0 : M(r, c)));  // no "-0"
      width = std::max(width, cells.back().size());
    }
  std::string s;
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    s += "  [";
    for (Eigen::Index c = 0; c < M.cols(); ++c) {
      const std::string& x = cells[static_cast<std::size_t>(r * M.cols() + c)];
      if (c > 0) s += ' ';
      s.append(width - x.size(), ' ').append(x);
    }
    s += "]\n";
  }
  return s;
}

// "a * master + b" ("- |b|" for b < 0).
std::string coupling(const Robot& robot, const JointCoupling& c) {
  return shortestNumber(c.multiplier) + " * " + robot.joints()[static_cast<std::size_t>(c.master)].name +
         (std::signbit(c.offset) ? " - " : " + ") + shortestNumber(std::abs(c.offset));
}

std::string padded(const std::string& s, std::size_t width) { return s + std::string(width > s.size() ? width - s.size() : 1, ' '); }

}  // namespace

std::string describeRobot(const Robot& robot) {
  std::ostringstream o;
  o << "robot '" << robot.name() << "': " << robot.numJoints() << " joints, base link '" << robot.baseLink()
    << "', tip link '" << robot.tipLink() << "'\n";
  std::size_t w = 10;
  for (const auto& j : robot.joints()) w = std::max(w, j.name.size() + 2);
  o << padded("joint", w) << padded("type", 12) << padded("lower", 22) << padded("upper", 22) << "velocity\n";
  for (const auto& j : robot.joints()) {
    const char* type = j.type == MotionType::Prismatic ? "prismatic" : (j.limits.bounded ? "revolute" : "continuous");
    const std::string lo = j.limits.bounded ? shortestNumber(j.limits.lower) : "none";
    const std::string hi = j.limits.bounded ? shortestNumber(j.limits.upper) : "none";
    const std::string v = hasVelocityLimit(j.limits) ? shortestNumber(j.limits.velocity) : "none";
    o << padded(j.name, w) << padded(type, 12) << padded(lo, 22) << padded(hi, 22) << v << "\n";
  }
  if (!robot.couplings().empty()) {
    o << "mimic joints (each follows its master; not joint coordinates; their limits are folded into the master's):\n";
    for (const auto& c : robot.couplings())
      o << "  " << c.joint << " = " << coupling(robot, c) << "\n";
  }
  for (const auto& warning : robot.warnings()) o << "warning: " << warning << "\n";
  RobotData data(robot);
  forwardKinematics(robot, Eigen::VectorXd::Zero(robot.numJoints()), data);
  const Pose X = linkPose(data, robot.tipIndex());
  Matrix6X J(6, robot.numJoints());
  frameJacobian(robot, data, robot.tipIndex(), X.p, J);
  o << "tip pose X_W_" << robot.tipLink() << " at q = 0 (m):\n" << matrixText(X.isometry().matrix());
  o << "tip Jacobian at q = 0 (rows v; w, in w, about the tip origin):\n" << matrixText(J);
  return o.str();
}

std::string describeTask(const TaskFile& tf) {
  const Task& t = tf.task;
  std::ostringstream o;
  o << "task '" << t.name << "' from " << tf.path << "\n";
  o << "robot '" << t.robot.name() << "': " << t.numJoints() << " joints, base '" << t.robot.baseLink() << "', tip '"
    << t.robot.tipLink() << "'\n";
  for (int i = 0; i < t.numJoints(); ++i) {
    const auto& j = t.robot.joints()[static_cast<std::size_t>(i)];
    o << "  " << j.name << ": q0 = " << fmt("%.6g", t.q0[i]) << ", weight " << fmt("%.6g", t.joint_weights[i]);
    if (j.limits.bounded) o << ", limits [" << fmt("%.6g", j.limits.lower) << ", " << fmt("%.6g", j.limits.upper) << "]";
    o << ", velocity limit "
      << (hasVelocityLimit(j.limits) ? fmt("%.6g", j.limits.velocity * t.solver.velocity_limit_factor) : "none")
      << ", acceleration limit "
      << fmt("%.6g", t.acceleration_limits.size() ? t.acceleration_limits[i] : Task::kDefaultAcceleration) << "\n";
  }
  for (const auto& c : t.robot.couplings())
    o << "  " << c.joint << ": mimic, q = " << coupling(t.robot, c) << " (not a joint coordinate)\n";
  for (const auto& w : t.robot.warnings()) o << "  warning: " << w << "\n";
  std::vector<std::string> unames;
  for (const auto& u : t.uncertainty) unames.push_back(u.name);
  o << "uncertainty coordinates (" << t.numUncertain() << "):\n";
  for (const auto& u : t.uncertainty) {
    static const char* models[] = {"constant", "random_walk", "velocity"};
    o << "  " << u.name << ": value " << fmt("%.6g", u.value) << (u.estimated ? ", estimated, sigma " + fmt("%.6g", u.sigma) : ", known")
      << ", true " << fmt("%.6g", u.trueValue()) << ", model " << models[static_cast<int>(u.model)];
    if (u.process_noise > 0) o << ", process noise " << fmt("%.6g", u.process_noise);
    if (u.model == UncertaintyModel::Velocity) o << ", velocity " << fmt("%.6g", u.velocity);
    if (!u.fading_group.empty()) o << ", fading group '" << u.fading_group << "' (lambda " << fmt("%.6g", t.fadingFactor(u.fading_group)) << ")";
    o << "\n";
  }
  o << "objects:\n";
  for (const auto& ob : t.objects) o << "  " << ob.name << ": on " << ob.parent << ", X = " << primitives(ob.chain, unames) << "\n";
  o << "features (virtual kinematic chains):\n";
  for (const auto& f : t.features) {
    std::vector<std::string> names(f.coordinate_names.begin(), f.coordinate_names.end());
    o << "  " << f.name << ": " << f.typeName() << ", o1 = " << t.objects[static_cast<std::size_t>(f.o1)].name
      << ", o2 = " << t.objects[static_cast<std::size_t>(f.o2)].name;
    o << f.kind->describeParameters(f);
    o << ", on_loss " << (f.on_loss == LossPolicy::Hold ? "hold" : "drop");
    o << "\n    X_o1_o2 = " << primitives(f.chain, names) << "\n    initial:";
    for (int c = 0; c < 6; ++c) o << " " << names[static_cast<std::size_t>(c)] << "=" << fmt("%.6g", f.initial[c]);
    o << "\n";
    const std::vector<const char*> derived = f.kind->derivedOutputs();
    if (!derived.empty()) {
      o << "    derived outputs:";
      for (const char* d : derived) o << " " << f.name << "." << d;
      o << "\n";
    }
  }
  o << "constraints:\n";
  for (const auto& c : t.constraints) {
    if (c.inequality) {  // an output's bounds: the velocity damper K (lo - y) <= ydot <= K (hi - y)
      o << "  " << c.name << ": " << fmt("%.6g", c.lower) << " <= " << t.outputName(c.output) << " <= " << fmt("%.6g", c.upper)
        << " (velocity damper, gain " << fmt("%.6g", c.gain) << " 1/s), priority " << c.priority << "\n";
      continue;
    }
    o << "  " << c.name << ": " << t.outputName(c.output) << " = " << c.trajectory.describe() << ", gain "
      << fmt("%.6g", c.gain) << " 1/s, weight " << fmt("%.6g", c.weight) << ", priority " << c.priority << "\n";
  }
  o << "measurements:\n";
  for (const auto& m : t.measurements)
    o << "  " << m.name << ": " << t.features[static_cast<std::size_t>(m.feature)].name << "."
      << t.features[static_cast<std::size_t>(m.feature)].coordinate_names[static_cast<std::size_t>(m.coordinate)]
      << ", sigma " << fmt("%.6g", m.sigma) << ", range [" << fmt("%.6g", m.min_range) << ", " << fmt("%.6g", m.max_range)
      << "], on_timeout " << toString(m.on_timeout) << "\n";
  const auto& s = t.solver;
  o << "solver: damping_threshold " << fmt("%.6g", s.damping_threshold) << ", max_damping " << fmt("%.6g", s.max_damping)
    << ", rank_tolerance " << fmt("%.3g", s.rank_tolerance) << ", residual_tolerance " << fmt("%.3g", s.residual_tolerance)
    << ", velocity_limit_factor " << fmt("%.6g", s.velocity_limit_factor) << ", cholesky_fast_path "
    << (s.cholesky_fast_path ? "on" : "off") << ", active_set " << (s.active_set ? "on" : "off")
    << ", dual_bound " << (s.dual_bound ? "on" : "off") << ", box_path " << (s.box_path ? "on" : "off") << "\n";
  const auto& c = t.consistency;
  o << "consistency: max_iterations " << c.max_iterations << ", tolerance " << fmt("%.3g", c.tolerance)
    << ", singular_rcond " << fmt("%.3g", c.singular_rcond) << ", degraded_rcond " << fmt("%.3g", c.degraded_rcond)
    << (c.closed_form ? ", laser loops in closed form" : ", laser loops by Gauss-Newton") << "\n";
  const auto& e = t.estimator;
  if (e.type == EstimatorOptions::Type::Particle)
    o << "estimator: type particle (particle filter: " << e.particles << " particles, resample below ESS "
      << fmt("%.6g", e.resample_ess) << " N, tempering to ESS " << fmt("%.6g", e.tempering_ess) << " N in at most "
      << e.tempering_stages << " stage(s) per cycle, Liu-West discount " << fmt("%.6g", e.liu_west_discount)
      << ", seed " << e.seed << "), gate " << fmt("%.6g", e.gate) << " (nu^2/S), lockout " << e.lockout
      << " readings, fading_period " << fmt("%.6g", e.fading_period) << " s\n";
  else if (e.type == EstimatorOptions::Type::MultiHypothesis)
    o << "estimator: type multi_hypothesis (" << e.hypotheses << " unscented Kalman filters from draws over the prior, "
      << "spread " << (e.hypothesis_spread > 0 ? fmt("%.6g", e.hypothesis_spread) : std::string("auto"))
      << ", seed " << e.seed << "; the best by posterior weight), gate " << fmt("%.6g", e.gate) << " (nu^2/S), lockout "
      << e.lockout << " readings, fading_period " << fmt("%.6g", e.fading_period) << " s\n";
  if (e.hand_over)
    o << "estimator: hand-over after " << fmt("%.6g", e.hand_over_after) << " s to type " << toString(e.hand_over_to)
      << (e.hand_over_prior_covariance ? " from the first's mean and the prior's covariance" : " from the first's mean and covariance")
      << " (below)\n";
  const bool sampling = e.type == EstimatorOptions::Type::Particle || e.type == EstimatorOptions::Type::MultiHypothesis;
  const EstimatorOptions::Type kalman = e.hand_over ? e.hand_over_to : e.type;
  if (sampling && !e.hand_over) {
  } else if (kalman == EstimatorOptions::Type::Ukf)
    o << "estimator: type ukf (unscented Kalman filter, scaled sigma points: ukf_alpha " << fmt("%.6g", e.ukf_alpha)
      << ", ukf_beta " << fmt("%.6g", e.ukf_beta) << ", ukf_kappa " << fmt("%.6g", e.ukf_kappa) << ", ukf_retries "
      << e.ukf_retries << "), gate " << fmt("%.6g", e.gate) << " (nu^2/S), lockout " << e.lockout
      << " readings, fading_period " << fmt("%.6g", e.fading_period) << " s, min_variance "
      << fmt("%.3g", e.min_variance) << "\n";
  else if (kalman == EstimatorOptions::Type::Smoother)
    o << "estimator: type smoother (sliding-window MAP: window " << e.window << " cycles, " << e.iterations
      << " Gauss-Newton pass(es) per cycle, arrival cost by EKF updates), gate " << fmt("%.6g", e.gate)
      << " (nu^2/S), fading_period " << fmt("%.6g", e.fading_period) << " s, min_variance "
      << fmt("%.3g", e.min_variance) << "\n";
  else
    o << "estimator: type ekf (extended Kalman filter), gate " << fmt("%.6g", e.gate) << " (nu^2/S), lockout "
      << e.lockout << " readings, iterations " << e.iterations << ", fading_period " << fmt("%.6g", e.fading_period)
      << " s, min_variance " << fmt("%.3g", e.min_variance) << ", second_order "
      << (e.second_order == EstimatorOptions::SecondOrder::Auto ? "auto"
          : e.second_order == EstimatorOptions::SecondOrder::On ? "on" : "off")
      << " (threshold " << fmt("%.3g", e.second_order_threshold) << ", recheck every " << e.second_order_recheck
      << " cycles)\n";
  // Every estimator type: the monitors and the start-up batch (EstimatorOptions).
  o << "estimator monitors: observability_window " << fmt("%.6g", e.observability_window) << " s, observability_check "
    << e.observability_check << " updates, observability_threshold " << fmt("%.3g", e.observability_threshold)
    << ", divergence_window " << e.divergence_window << " cycles"
    << (e.divergence_window > 0 ? ", divergence_probability " + fmt("%.3g", e.divergence_probability) : std::string(" (off)"))
    << ", startup_batch " << e.startup_batch << " cycles"
    << (e.startup_batch > 0 ? " (" + std::to_string(e.startup_batch_per_cycle) + " per cycle)" : std::string(" (off)"))
    << "\n";
  const auto& rt = t.runtime;
  o << "runtime: watchdog_timeout " << fmt("%.6g", rt.watchdog_timeout) << " s" << (rt.watchdog_timeout > 0 ? "" : " (off)")
    << ", limit_joint_positions " << (rt.limit_joint_positions ? "on" : "off") << " (margin "
    << fmt("%.6g", rt.joint_limit_margin) << "), required [";
  for (std::size_t k = 0; k < rt.required.size(); ++k)
    o << (k ? ", " : "") << t.features[static_cast<std::size_t>(rt.required[k])].name;
  o << "], transition_time " << fmt("%.6g", rt.transition_time) << " s, reacquire_time " << fmt("%.6g", rt.reacquire_time)
    << " s, rejoin_time " << fmt("%.6g", rt.rejoin_time) << " s, rejoin_speed " << fmt("%.6g", rt.rejoin_speed)
    << " m/s\n";
  const auto& sim = tf.simulation;
  o << "simulation: dt " << fmt("%.6g", sim.dt) << " s, duration " << fmt("%.6g", sim.duration) << " s, seed " << sim.seed
    << ", encoder resolution " << fmt("%.6g", sim.encoder.resolution) << ", encoder noise " << fmt("%.6g", sim.encoder.noise)
    << ", measurement noise " << (sim.measurement_noise ? "on" : "off") << ", log.csv "
    << (sim.log_rate > 0 ? fmt("%.6g", sim.log_rate) + " rows per s" : std::string("every cycle")) << "\n";
  for (const SensorFault& f : sim.faults) {  // simulation.faults, in SI units
    static const char* kinds[] = {"dropout", "outlier", "nan", "inf", "stop", "estimate_offset"};
    o << "  fault " << kinds[static_cast<int>(f.kind)] << ": ";
    if (f.kind == SensorFault::Kind::EstimateOffset) {
      o << t.uncertainty[static_cast<std::size_t>(f.coordinate)].name << " + " << fmt("%.6g", f.magnitude)
        << (RunLog::isAngle(t, f.coordinate) ? " rad" : " m") << " at " << fmt("%.6g", f.from) << " s\n";
      continue;
    }
    o << "measurement " << t.measurements[static_cast<std::size_t>(f.measurement)].name << " from " << fmt("%.6g", f.from)
      << " s" << (f.kind == SensorFault::Kind::Stop || f.to >= 1e300 ? std::string(" on") : " to " + fmt("%.6g", f.to) + " s");
    if (f.kind == SensorFault::Kind::Outlier) o << ", magnitude " << fmt("%.6g", f.magnitude) << " m";
    o << "\n";
  }
  return o.str();
}

}  // namespace itasc
