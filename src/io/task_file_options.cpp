// The options' sections of a task file: solver, consistency, estimator, runtime, simulation
// (docs/task-file.md).
#include "task_file_sections.hpp"

namespace itasc::detail {

void parseSolver(const Node& s, SolverOptions& o) {
  s.allowKeys({"damping_threshold", "max_damping", "rank_tolerance", "residual_tolerance", "velocity_limit_factor",
               "cholesky_fast_path", "active_set", "dual_bound", "box_path"});
  o.damping_threshold = s.nonNegative("damping_threshold", o.damping_threshold);
  o.max_damping = s.nonNegative("max_damping", o.max_damping);
  o.rank_tolerance = s.positive("rank_tolerance", o.rank_tolerance);
  o.residual_tolerance = s.positive("residual_tolerance", o.residual_tolerance);
  o.velocity_limit_factor = s.positive("velocity_limit_factor", o.velocity_limit_factor);
  if (o.velocity_limit_factor > 1) s["velocity_limit_factor"].fail("must be in (0, 1]");
  if (s.has("cholesky_fast_path")) o.cholesky_fast_path = s["cholesky_fast_path"].toBool();
  if (s.has("active_set")) o.active_set = s["active_set"].toBool();
  if (s.has("dual_bound")) o.dual_bound = s["dual_bound"].toBool();
  if (s.has("box_path")) o.box_path = s["box_path"].toBool();
}

void parseConsistency(const Node& c, ConsistencyOptions& o) {
  c.allowKeys({"max_iterations", "tolerance", "singular_rcond", "degraded_rcond", "closed_form"});
  const long it = c.has("max_iterations") ? c["max_iterations"].toInt() : o.max_iterations;
  if (it < 1 || it > 1000) c["max_iterations"].fail("must be from 1 to 1000");
  o.max_iterations = static_cast<int>(it);
  o.tolerance = c.positive("tolerance", o.tolerance);
  o.singular_rcond = c.positive("singular_rcond", o.singular_rcond);
  o.degraded_rcond = c.positive("degraded_rcond", o.degraded_rcond);
  if (c.has("closed_form")) o.closed_form = c["closed_form"].toBool();
}

void parseEstimator(const Node& e, Task& task) {
  e.allowKeys({"type", "gate", "fading_period", "second_order", "second_order_threshold", "second_order_recheck",
               "iterations", "lockout", "observability_window", "observability_check", "observability_threshold",
               "startup_batch", "startup_batch_per_cycle", "ukf_alpha", "ukf_beta", "ukf_kappa", "ukf_retries",
               "divergence_window", "divergence_probability", "particles", "resample_ess", "tempering_ess",
               "tempering_stages", "liu_west_discount", "seed", "hypotheses", "hypothesis_spread", "hand_over", "window"});
  using Type = EstimatorOptions::Type;
  EstimatorOptions& o = task.estimator;
  if (e.has("type")) {
    const std::string type = e["type"].toString();
    if (type == "ekf") o.type = Type::Ekf;
    else if (type == "ukf") o.type = Type::Ukf;
    else if (type == "particle") o.type = Type::Particle;
    else if (type == "multi_hypothesis") o.type = Type::MultiHypothesis;
    else if (type == "smoother") o.type = Type::Smoother;
    else e["type"].fail("unknown estimator type '" + type + "' (ekf, ukf, particle, multi_hypothesis, smoother)");
  }
  if (e.has("hand_over")) {
    const Node h = e["hand_over"];
    h.allowKeys({"to", "after", "covariance"});
    if (o.type != Type::Particle && o.type != Type::MultiHypothesis)
      h.fail(std::string("a hand-over starts from estimator type particle or multi_hypothesis (this estimator is ") +
             toString(o.type) + ")");
    const std::string to = h.required("to").toString();
    if (to == "ekf") o.hand_over_to = Type::Ekf;
    else if (to == "ukf") o.hand_over_to = Type::Ukf;
    else if (to == "smoother") o.hand_over_to = Type::Smoother;
    else h["to"].fail("unknown estimator '" + to + "' to hand over to (ekf, ukf, smoother)");
    o.hand_over = true;
    o.hand_over_after = h.positive("after", o.hand_over_after);
    if (h.has("covariance")) {
      const std::string c = h["covariance"].toString();
      if (c == "prior") o.hand_over_prior_covariance = true;
      else if (c != "handed") h["covariance"].fail("unknown hand-over covariance '" + c + "' (handed, prior)");
    }
  }
  // Keys of one estimator given to another are refused, not silently ignored. A hand-over's
  // second estimator takes its own keys; the multi-hypothesis start's hypotheses are UKFs.
  auto runs = [&](Type t) { return o.type == t || (o.hand_over && o.hand_over_to == t); };
  const bool ukf_keys = runs(Type::Ukf) || o.type == Type::MultiHypothesis;
  const std::string this_one = o.hand_over ? std::string(toString(o.type)) + " handing over to " + toString(o.hand_over_to)
                                           : std::string(toString(o.type));
  for (const char* k : {"second_order", "second_order_threshold", "second_order_recheck"})
    if (!runs(Type::Ekf) && e.has(k)) e[k].fail("applies to estimator type ekf only (this estimator is " + this_one + ")");
  if (!runs(Type::Ekf) && !runs(Type::Smoother) && e.has("iterations"))
    e["iterations"].fail("applies to estimator types ekf and smoother only (this estimator is " + this_one + ")");
  if (!runs(Type::Smoother) && e.has("window"))
    e["window"].fail("applies to estimator type smoother only (this estimator is " + this_one + ")");
  // The smoother's window, in cycles (readings of one cycle each): at least one cycle.
  o.window = e.intIn("window", o.window, 1, 100000,
                     "must be from 1 to 100000 cycles (a window shorter than one cycle holds no reading)");
  for (const char* k : {"ukf_alpha", "ukf_beta", "ukf_kappa", "ukf_retries"})
    if (!ukf_keys && e.has(k))
      e[k].fail("applies to estimator type ukf only (and to the hypotheses of multi_hypothesis; this estimator is " +
                this_one + ")");
  for (const char* k : {"particles", "resample_ess", "tempering_ess", "tempering_stages", "liu_west_discount"})
    if (o.type != Type::Particle && e.has(k))
      e[k].fail("applies to estimator type particle only (this estimator is " + this_one + ")");
  for (const char* k : {"hypotheses", "hypothesis_spread"})
    if (o.type != Type::MultiHypothesis && e.has(k))
      e[k].fail("applies to estimator type multi_hypothesis only (this estimator is " + this_one + ")");
  if (e.has("seed") && o.type != Type::Particle && o.type != Type::MultiHypothesis)
    e["seed"].fail("applies to estimator types particle and multi_hypothesis only (this estimator is " + this_one + ")");
  o.particles = e.intIn("particles", o.particles, 1, 1000000, "must be from 1 to 1000000 particles");
  o.tempering_stages = e.intIn("tempering_stages", o.tempering_stages, 1, 100, "must be from 1 to 100 stages per cycle");
  o.hypotheses = e.intIn("hypotheses", o.hypotheses, 2, 256, "must be from 2 to 256 hypotheses");
  if (e.has("seed")) {
    const long sd = e["seed"].toInt();
    if (sd < 0) e["seed"].fail("must not be negative, got " + std::to_string(sd));
    o.seed = static_cast<std::uint64_t>(sd);
  }
  for (const char* k : {"resample_ess", "tempering_ess"}) {
    if (!e.has(k)) continue;
    const double v = e[k].toDouble();
    if (!(v > 0 && v <= 1)) e[k].fail("must be in (0, 1] (a fraction of the particles), got " + Node::fmt(v));
    (std::string(k) == "resample_ess" ? o.resample_ess : o.tempering_ess) = v;
  }
  if (e.has("liu_west_discount")) {
    const double v = e["liu_west_discount"].toDouble();
    if (!(v > 1.0 / 3.0 && v < 1)) e["liu_west_discount"].fail("must be in (1/3, 1), got " + Node::fmt(v));
    o.liu_west_discount = v;
  }
  if (e.has("hypothesis_spread")) {
    const double v = e["hypothesis_spread"].toDouble();
    if (!(v >= 0 && v < 1)) e["hypothesis_spread"].fail("must be in (0, 1) (0: the default), got " + Node::fmt(v));
    o.hypothesis_spread = v;
  }
  if (e.has("ukf_alpha")) {
    const double a = e["ukf_alpha"].toDouble();
    if (!(a > 0 && a <= 1)) e["ukf_alpha"].fail("must be in (0, 1], got " + Node::fmt(a));
    task.estimator.ukf_alpha = a;
  }
  task.estimator.ukf_beta = e.nonNegative("ukf_beta", task.estimator.ukf_beta);
  task.estimator.ukf_kappa = e.nonNegative("ukf_kappa", task.estimator.ukf_kappa);
  task.estimator.ukf_retries = e.intIn("ukf_retries", task.estimator.ukf_retries, 0, 20, "must be from 0 to 20 retries");
  task.estimator.observability_window = e.positive("observability_window", task.estimator.observability_window);
  task.estimator.observability_threshold = e.positive("observability_threshold", task.estimator.observability_threshold);
  task.estimator.observability_check = e.intIn("observability_check", task.estimator.observability_check,
                 1, 1000000, "must be from 1 to 1000000 updates");
  task.estimator.lockout = e.intIn("lockout", task.estimator.lockout, 1, 100000000, "must be from 1 to 1e8 readings");
  task.estimator.startup_batch = e.intIn("startup_batch", task.estimator.startup_batch,
                 0, 1000000, "must be from 0 (off) to 1000000 cycles");
  task.estimator.startup_batch_per_cycle = e.intIn("startup_batch_per_cycle", task.estimator.startup_batch_per_cycle,
                 2, 1000000, "must be from 2 to 1000000 stored cycles");
  task.estimator.iterations = e.intIn("iterations", task.estimator.iterations, 1, 20,
                                      runs(Type::Smoother) ? "must be from 1 to 20 Gauss-Newton passes per cycle"
                                                           : "must be from 1 to 20");
  task.estimator.divergence_window = e.intIn("divergence_window", task.estimator.divergence_window, 0, 1000000,
                                             "must be from 0 (off) to 1000000 cycles");
  if (e.has("divergence_probability")) {
    const double p = e["divergence_probability"].toDouble();
    if (!(p > 0 && p < 0.5)) e["divergence_probability"].fail("must be in (0, 0.5)");
    task.estimator.divergence_probability = p;
  }
  task.estimator.gate = e.positive("gate", task.estimator.gate);
  if (e.has("second_order")) {
    const std::string so = e["second_order"].toString();
    using SO = EstimatorOptions::SecondOrder;
    if (so == "auto") task.estimator.second_order = SO::Auto;
    else if (so == "on") task.estimator.second_order = SO::On;
    else if (so == "off") task.estimator.second_order = SO::Off;
    else e["second_order"].fail("expected auto, on or off, got '" + so + "'");
  }
  task.estimator.second_order_threshold = e.positive("second_order_threshold", task.estimator.second_order_threshold);
  task.estimator.second_order_recheck = e.intIn("second_order_recheck", task.estimator.second_order_recheck,
                 1, 1000000, "must be from 1 to 1000000 cycles");
  task.estimator.fading_period = e.positive("fading_period", task.estimator.fading_period);
}

void parseRuntime(const Node& r, const Task& task, RuntimeOptions& o) {
  r.allowKeys({"watchdog_timeout", "limit_joint_positions", "joint_limit_margin", "required", "transition_time",
               "reacquire_time", "rejoin_time", "rejoin_speed"});
  o.transition_time = r.positive("transition_time", o.transition_time);
  o.rejoin_time = r.positive("rejoin_time", o.rejoin_time);
  o.rejoin_speed = r.positive("rejoin_speed", o.rejoin_speed);
  o.reacquire_time = r.nonNegative("reacquire_time", o.reacquire_time);
  if (r.has("required")) {
    const Node list = r["required"];
    list.requireSeq();
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string name = list.at(i).toString();
      const int f = task.featureIndex(name);
      if (f < 0) list.at(i).fail("unknown feature '" + name + "'");
      o.required.push_back(f);
    }
  }
  o.joint_limit_margin = r.nonNegative("joint_limit_margin", o.joint_limit_margin);
  o.watchdog_timeout = r.nonNegative("watchdog_timeout", o.watchdog_timeout);
  if (r.has("limit_joint_positions")) o.limit_joint_positions = r["limit_joint_positions"].toBool();
}

void parseSimulation(const Node& s, const Task& task, SimulationOptions& o) {
  s.allowKeys({"dt", "duration", "seed", "encoder", "measurement_noise", "faults", "log_rate"});
  if (s.has("faults")) {
    const Node fl = s["faults"];
    fl.requireSeq();
    for (std::size_t i = 0; i < fl.size(); ++i) {
      const Node f = fl.at(i);
      SensorFault sf;
      const std::string type = f.required("type").toString();
      if (type == "estimate_offset") {  // a wrong estimate forced once at `from`
        f.allowKeys({"type", "coordinate", "from", "magnitude", "magnitude_deg"});
        sf.kind = SensorFault::Kind::EstimateOffset;
        const std::string name = f.required("coordinate").toString();
        sf.coordinate = task.uncertaintyIndex(name);
        if (sf.coordinate < 0 || !task.uncertainty[static_cast<std::size_t>(sf.coordinate)].estimated)
          f["coordinate"].fail("'" + name + "' is not an estimated uncertainty coordinate");
        sf.from = f.required("from").toDouble();
        if (f.has("magnitude") == f.has("magnitude_deg")) f.fail("needs one of magnitude, magnitude_deg");
        sf.magnitude = f.has("magnitude") ? f["magnitude"].toDouble() : f["magnitude_deg"].toDouble() * M_PI / 180.0;
        o.faults.push_back(sf);
        continue;
      }
      f.allowKeys({"type", "measurement", "from", "to", "magnitude"});
      if (type == "dropout") sf.kind = SensorFault::Kind::Dropout;
      else if (type == "outlier") sf.kind = SensorFault::Kind::Outlier;
      else if (type == "nan") sf.kind = SensorFault::Kind::NotANumber;
      else if (type == "inf") sf.kind = SensorFault::Kind::Infinity;
      else if (type == "stop") sf.kind = SensorFault::Kind::Stop;
      else f["type"].fail("unknown fault '" + type + "' (dropout, outlier, nan, inf, stop, estimate_offset)");
      const std::string mname = f.required("measurement").toString();
      for (std::size_t j = 0; j < task.measurements.size(); ++j)
        if (task.measurements[j].name == mname) sf.measurement = static_cast<int>(j);
      if (sf.measurement < 0) f["measurement"].fail("unknown measurement '" + mname + "'");
      sf.from = f.nonNegative("from", 0.0);
      sf.to = f.getDouble("to", 1e300);
      if (!(sf.to > sf.from)) f["to"].fail("must be after 'from'");
      sf.magnitude = f.getDouble("magnitude", sf.magnitude);
      o.faults.push_back(sf);
    }
  }
  o.dt = s.positive("dt", o.dt);
  o.duration = s.positive("duration", o.duration);
  if (const std::string e = simulationStepsError(o.dt, o.duration); !e.empty())
    s[s.has("duration") ? "duration" : "dt"].fail(e);
  if (s.has("seed")) {
    const long seed = s["seed"].toInt();
    if (seed < 0) s["seed"].fail("must not be negative");
    o.seed = static_cast<std::uint64_t>(seed);
  }
  o.log_rate = s.nonNegative("log_rate", o.log_rate);  // Hz; 0: every cycle
  if (s.has("measurement_noise")) o.measurement_noise = s["measurement_noise"].toBool();
  if (s.has("encoder")) {
    const Node e = s["encoder"];
    e.allowKeys({"resolution", "noise"});
    o.encoder.resolution = e.nonNegative("resolution", 0.0);
    o.encoder.noise = e.nonNegative("noise", 0.0);
  }
}

}  // namespace itasc::detail
