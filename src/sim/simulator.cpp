#include "itasc/sim/simulator.hpp"

#include <chrono>
#include <cmath>

#include "itasc/error.hpp"
#include "itasc/task/feature_kind.hpp"

namespace itasc {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

Simulator::Simulator(const Task& task, const SimulationOptions& options)
    : controller_(task), options_(options), truth_robot_(controller_.task().robot), rng_(options.seed) {
  const Task& t = controller_.task();
  for (const auto& o : t.objects) truth_chains_.emplace_back(o.chain);
  for (int f = 0; f < t.numFeatures(); ++f)
    if (t.features[static_cast<std::size_t>(f)].kind->sensedCoordinate() >= 0) lasers_.push_back(f);
  for (const auto& m : t.measurements) {
    const auto& f = t.features[static_cast<std::size_t>(m.feature)];
    if (f.kind->sensedCoordinate() < 0 || m.coordinate != f.kind->sensedCoordinate())
      throw ConfigError("measurement '" + m.name + "': the simulator simulates laser distances only (coordinate z of a "
                        "laser_on_plane or laser_on_cylinder feature)");
  }
  chiu_true_ = t.trueUncertaintyValues();
  q_ = t.q0;
  q_meas_ = q_;
  qdot_ = Eigen::VectorXd::Zero(t.numJoints());
  z_ = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(t.measurements.size()), kNaN);
  spot_.assign(static_cast<std::size_t>(t.numFeatures()), Eigen::Vector3d::Constant(kNaN));
  spot_surface_.assign(static_cast<std::size_t>(t.numFeatures()), Eigen::Vector2d::Constant(kNaN));
  laser_distance_.assign(static_cast<std::size_t>(t.numFeatures()), kNaN);
  steps_ = static_cast<long>(std::floor(options_.duration / options_.dt + 0.5));
  rec_.q = &q_;
  rec_.q_meas = &q_meas_;
  rec_.qdot = &qdot_;
  rec_.z = &z_;
  rec_.chiu_true = &chiu_true_;
  rec_.spot = &spot_;
  rec_.spot_surface = &spot_surface_;
}

void Simulator::sense(double time) {
  const Task& t = controller_.task();
  forwardKinematics(t.robot, q_, truth_robot_);
  for (int f : lasers_) {
    const auto& fe = t.features[static_cast<std::size_t>(f)];
    const ObjectFrame& o1 = t.objects[static_cast<std::size_t>(fe.o1)];
    const ObjectFrame& o2 = t.objects[static_cast<std::size_t>(fe.o2)];
    const Pose X_W_O1 = forwardKinematics(o1.chain, chiu_true_.data(), linkPose(truth_robot_, o1.link),
                                          truth_chains_[static_cast<std::size_t>(fe.o1)]);
    const Pose X_W_O2 = forwardKinematics(o2.chain, chiu_true_.data(), linkPose(truth_robot_, o2.link),
                                          truth_chains_[static_cast<std::size_t>(fe.o2)]);
    const std::size_t fi = static_cast<std::size_t>(f);
    SensedSpot hit;
    if (fe.kind->sense(fe, X_W_O1, X_W_O2, hit)) {  // ray cast on the true surface
      laser_distance_[fi] = hit.distance;
      spot_[fi] = hit.spot_W;
      spot_surface_[fi] = hit.surface;
    } else {
      laser_distance_[fi] = kNaN;
      spot_[fi].setConstant(kNaN);
      spot_surface_[fi].setConstant(kNaN);
    }
  }
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (std::size_t j = 0; j < t.measurements.size(); ++j) {
    const Measurement& m = t.measurements[j];
    const double s = laser_distance_[static_cast<std::size_t>(m.feature)];
    const double noise = options_.measurement_noise ? m.sigma * gauss(rng_) : 0.0;
    z_[static_cast<Eigen::Index>(j)] = (std::isfinite(s) && s >= m.min_range && s <= m.max_range) ? s + noise : kNaN;
  }
  for (const SensorFault& f : options_.faults) {
    if (f.kind == SensorFault::Kind::EstimateOffset) continue;  // not a reading (run())
    const bool active = f.kind == SensorFault::Kind::Stop ? time >= f.from : (time >= f.from && time < f.to);
    if (!active) continue;
    double& v = z_[f.measurement];
    switch (f.kind) {
      case SensorFault::Kind::Dropout:
      case SensorFault::Kind::Stop: v = kNaN; break;
      case SensorFault::Kind::Outlier: v += f.magnitude; break;
      case SensorFault::Kind::NotANumber: v = kNaN; break;
      case SensorFault::Kind::Infinity: v = std::numeric_limits<double>::infinity(); break;
      case SensorFault::Kind::EstimateOffset: break;
    }
  }
}

void Simulator::measure() {
  const Task& t = controller_.task();
  sense(time());
  const EncoderOptions& enc = options_.encoder;
  for (int i = 0; i < t.numJoints(); ++i) {
    double v = q_[i];
    if (enc.noise > 0) v += enc.noise * gauss_(rng_);
    if (enc.resolution > 0) v = enc.resolution * std::round(v / enc.resolution);
    q_meas_[i] = v;
  }
}

void Simulator::apply(const Eigen::VectorXd& qdot) {
  const Task& t = controller_.task();
  // The true world moves on: the robot follows qdot (eq. 14), moving objects move.
  q_.noalias() += options_.dt * qdot;
  for (int i = 0; i < t.numUncertain(); ++i) {
    const auto& u = t.uncertainty[static_cast<std::size_t>(i)];
    if (u.model == UncertaintyModel::Velocity) chiu_true_[i] += u.velocity * options_.dt;
    if (u.model != UncertaintyModel::Constant && u.process_noise > 0)
      chiu_true_[i] += u.process_noise * std::sqrt(options_.dt) * gauss_(rng_);
  }
  ++k_;
}

bool Simulator::step(const std::function<void(const StepRecord&)>& record) {
  if (done()) return false;
  const double time = this->time();
  measure();
  // A wrong estimate forced once (SensorFault::EstimateOffset), before the cycle at `from`.
  for (const SensorFault& f : options_.faults)
    if (f.kind == SensorFault::Kind::EstimateOffset && time >= f.from && time - options_.dt < f.from)
      (void)controller_.offsetEstimate(f.coordinate, f.magnitude);
  const auto t0 = std::chrono::steady_clock::now();
  rec_.status = controller_.step(time, q_meas_, z_, qdot_);
  const auto t1 = std::chrono::steady_clock::now();
  rec_.t = time;
  rec_.step_seconds = std::chrono::duration<double>(t1 - t0).count();
  record(rec_);
  apply(qdot_);
  return true;
}

void Simulator::run(const std::function<void(const StepRecord&)>& record) {
  while (step(record)) {
  }
}

}  // namespace itasc
