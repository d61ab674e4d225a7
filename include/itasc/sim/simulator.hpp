#pragma once
// The simulator of section VI: a *true* world with its own chi_u, a velocity-controlled robot
// (eq. 14: q integrated from qdot_d at a fixed dt, explicit Euler), optional encoder
// quantisation and noise (the experiment's robot), and laser sensors by ray casting on the
// true surfaces with Gaussian noise and range limits. The controller sees only the encoder
// values and the readings; it never sees the truth.

#include <functional>
#include <random>
#include <vector>

#include "itasc/runtime/controller.hpp"
#include "itasc/sim/simulation_options.hpp"

namespace itasc {

/// What happened in one cycle: inputs, outputs and the truth, for logs and summaries.
struct StepRecord {
  double t = 0;
  const Eigen::VectorXd* q = nullptr;      ///< true joint positions
  const Eigen::VectorXd* q_meas = nullptr; ///< encoder values (what the controller saw)
  const Eigen::VectorXd* qdot = nullptr;   ///< commanded = applied joint velocities
  const Eigen::VectorXd* z = nullptr;      ///< readings, NaN: none
  const Eigen::VectorXd* chiu_true = nullptr;
  /// Per laser feature: world position of the true spot (NaN if the beam misses) and its two
  /// surface coordinates on the true surface (plane: x, y; cylinder: x, alpha).
  const std::vector<Eigen::Vector3d>* spot = nullptr;
  const std::vector<Eigen::Vector2d>* spot_surface = nullptr;
  CycleStatus status;
  double step_seconds = 0;  ///< wall-clock time of Controller::step
};

class Simulator {
 public:
  /// Configuration time: builds the controller and the true world. Throws ConfigError.
  Simulator(const Task& task, const SimulationOptions& options);

  /// Runs the remaining cycles (from t = 0 unless step() was called) to the duration; calls
  /// `record` after every cycle.
  void run(const std::function<void(const StepRecord&)>& record);

  /// One cycle of run(): sense at time(), the controller's step, `record`, the world moves on by
  /// dt. Returns false (and does nothing) once every cycle has run. A loop of step() gives the
  /// same cycles, bit for bit, as run().
  bool step(const std::function<void(const StepRecord&)>& record);
  /// Cycles of a run: round(duration / dt) + 1 (t = 0 .. duration).
  long cycles() const { return steps_ + 1; }
  /// Index of the next cycle (0 .. cycles()); its time is cycle() * dt.
  long cycle() const { return k_; }
  double time() const { return static_cast<double>(k_) * options_.dt; }
  bool done() const { return k_ > steps_; }

  /// The plant alone, for a controller of one's own (the Python control loop): measure() senses
  /// at time() (laser readings and encoder values, with the noise of run(), in the same order),
  /// apply(qdot) moves the true world on by dt and counts the cycle. The simulator's own
  /// controller is not stepped. Precondition of apply: qdot.size() == numJoints().
  void measure();
  void apply(const Eigen::VectorXd& qdot);
  const Eigen::VectorXd& measuredJoints() const { return q_meas_; }
  const Eigen::VectorXd& readings() const { return z_; }
  const Eigen::VectorXd& trueJoints() const { return q_; }

  Controller& controller() { return controller_; }
  const Controller& controller() const { return controller_; }
  const Task& task() const { return controller_.task(); }
  const SimulationOptions& options() const { return options_; }
  /// Indices of the laser features (those with spot logs), in feature order.
  const std::vector<int>& laserFeatures() const { return lasers_; }
  const Eigen::VectorXd& trueChiu() const { return chiu_true_; }
  /// Overrides the truth (Monte-Carlo runs); must be called before run().
  void setTrueChiu(const Eigen::VectorXd& chiu) { chiu_true_ = chiu; }

 private:
  void sense(double t);
  Controller controller_;
  SimulationOptions options_;
  RobotData truth_robot_;
  std::vector<ChainData> truth_chains_;  // per object
  std::vector<int> lasers_;
  Eigen::VectorXd chiu_true_, q_, q_meas_, qdot_, z_;
  std::vector<Eigen::Vector3d> spot_;
  std::vector<Eigen::Vector2d> spot_surface_;
  std::vector<double> laser_distance_;  // per feature, NaN if none
  std::mt19937_64 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};  // encoder and process noise (run's stream)
  long steps_ = 0, k_ = 0;
  StepRecord rec_;
};

}  // namespace itasc
