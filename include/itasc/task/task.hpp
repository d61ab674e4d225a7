#pragma once
// The task model (immutable after configuration): robot, uncertainty coordinates, object
// frames, virtual kinematic chains (features), outputs and constraints, measurements, and the
// options of the algorithms that run it. Built from a YAML task file (io/task_file.hpp) or
// directly through this API; `validateTask` checks a hand-built one.

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "itasc/estimation/estimator_options.hpp"
#include "itasc/kinematics/robot.hpp"
#include "itasc/solver/solver_options.hpp"
#include "itasc/task/object_frame.hpp"
#include "itasc/task/trajectory.hpp"
#include "itasc/task/uncertainty.hpp"
#include "itasc/task/virtual_kinematic_chain.hpp"

namespace itasc {

/// An output y_i = C_q q + C_f chi_f (eq. 15, 17): one feature coordinate or one joint; or a
/// function y_i = h(chi_f) of one feature's coordinates that its kind defines
/// (FeatureKind::derivedOutputs, e.g. a laser's incidence angle), with C_f = dh/dchi_f.
struct Output {
  enum class Kind { Feature, Joint, Derived };
  Kind kind = Kind::Feature;
  int feature = -1;     ///< VKC index (Kind::Feature, Kind::Derived)
  int coordinate = -1;  ///< coordinate index in that VKC, 0..5 (Kind::Feature)
  int joint = -1;       ///< joint index (Kind::Joint)
  int derived = -1;     ///< index in the kind's derivedOutputs() (Kind::Derived)
};

/// A constraint y_i = y_d,i(t) with feedback (eq. 22): ydot = ydot_d + K_p (y_d - y).
struct Constraint {
  std::string name;
  Output output;
  Trajectory trajectory;
  double gain = 10.0;   ///< K_p (1/s)
  double weight = 1.0;  ///< constraint weight W_y within its priority level (> 0)
  int priority = 1;     ///< 1 is the highest; level k acts in the null space of levels < k
  /// An inequality (task file: `bounds` on an output): lower <= y <= upper instead of y = y_d,
  /// held by the velocity damper K (lower - y) <= ydot <= K (upper - y), K = `gain` (> 0); an
  /// infinite bound for a one-sided one. It ranks above the equalities of its priority level
  /// and binds every level below (VelocitySolver, the bounded solve). `trajectory` is unused.
  bool inequality = false;
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
};

/// The watchdog's action on a measurement that stopped arriving: only the estimator misses it
/// (the task goes on with the estimate as it is, the feature reported degraded); its feature's
/// constraints leave the cycle until readings return; or the robot holds (a controlled stop).
enum class TimeoutAction : std::uint8_t { DropMeasurement, DropFeature, Hold };
const char* toString(TimeoutAction a);

/// A measurement z = S chi_f + v (eq. 13, 28): one feature coordinate, e.g. a laser distance.
struct Measurement {
  std::string name;
  int feature = -1;
  int coordinate = -1;
  double sigma = 1e-3;       ///< standard deviation of v (unit of the coordinate)
  double min_range = 0.0;    ///< laser: no reading below (m)
  double max_range = 1e300;  ///< laser: no reading above (m)
  /// What the watchdog does when this measurement has had no usable reading for longer than
  /// runtime.watchdog_timeout (docs/design.md "When a loop breaks").
  TimeoutAction on_timeout = TimeoutAction::DropMeasurement;
};

struct ConsistencyOptions {
  int max_iterations = 10;          ///< Gauss-Newton iteration cap per VKC and call
  double tolerance = 1e-12;         ///< |loop residual| (m and rad) for convergence
  double no_solution_residual = 1e-6;  ///< residual left at the cap above which the loop has no solution
  double singular_rcond = 1e-9;     ///< J_f with reciprocal condition below this: singular
  double degraded_rcond = 1e-4;     ///< below this: near a feature singularity (degraded)
  bool closed_form = true;          ///< laser features: solve the loop in closed form (laser_closure.hpp)
};

/// Safety of the runtime cycle (ROBUSTNESS.md): all on by default.
struct RuntimeOptions {
  /// Watchdog: when a measurement has had no usable reading for this long (s), the command
  /// is zeroed (the robot holds) until readings return. 0 disables it.
  double watchdog_timeout = 0.5;
  /// Joint-position limits as bounds on qdot in the velocity solver (SafetyFilter::bounds):
  /// each bounded joint brakes at its acceleration limit so that it stops `joint_limit_margin`
  /// inside its URDF limits.
  bool limit_joint_positions = true;
  double joint_limit_margin = 0.01;  ///< rad (revolute) or m (prismatic), >= 0
  /// Features that must be served for the robot to move at all (indices): while one of them is
  /// not ok or degraded, the robot holds (a controlled stop). Empty: the task goes on with the
  /// features it has.
  std::vector<int> required;
  /// The velocity ramp (s, > 0): when a feature leaves or re-enters the cycle, the command
  /// blends from the last one to the new solve over this time (at least the time the
  /// acceleration limits need), so that qdot has no step (FeatureHealth, docs/design.md).
  double transition_time = 0.1;
  /// Re-entry hysteresis (s, >= 0): a lost feature re-enters when its loop has closed
  /// physically, with its target in view, for this long without a break.
  double reacquire_time = 0.05;
  /// A feature that re-enters rejoins its path from where its spot is (TaskRows::rejoin),
  /// instead of a step of its error: over this time at least (s, > 0), and no faster than
  /// rejoin_speed (m/s, > 0) along its surface at the rejoin's peak (FeatureKind::surfaceScale).
  /// A spot far from its path (a barrel's spot that drifted along the axis while the beam was
  /// steered back) then rejoins at the speed of a path, not in a burst of joint speed.
  double rejoin_time = 0.5;
  double rejoin_speed = 0.25;
};

struct Task {
  std::string name;
  Robot robot;
  Eigen::VectorXd q0;
  Eigen::VectorXd joint_weights;  ///< W_q (diagonal, > 0), default ones
  /// Per joint, rad/s^2 or m/s^2 (> 0): the deceleration the position-limit bounds brake with
  /// (URDF gives none; the task file's robot.acceleration_limits, default kDefaultAcceleration).
  Eigen::VectorXd acceleration_limits;
  static constexpr double kDefaultAcceleration = 10.0;
  std::vector<UncertaintyCoordinate> uncertainty;
  std::vector<ObjectFrame> objects;
  std::vector<VirtualKinematicChain> features;
  std::vector<Constraint> constraints;
  std::vector<Measurement> measurements;
  SolverOptions solver;
  ConsistencyOptions consistency;
  EstimatorOptions estimator;
  RuntimeOptions runtime;
  /// Fading factor lambda (>= 1) per fading group name; groups not listed do not fade.
  std::vector<std::pair<std::string, double>> fading_groups;

  int numJoints() const { return robot.numJoints(); }
  int numUncertain() const { return static_cast<int>(uncertainty.size()); }
  int numFeatures() const { return static_cast<int>(features.size()); }
  int numConstraints() const { return static_cast<int>(constraints.size()); }
  int uncertaintyIndex(const std::string& n) const;
  int objectIndex(const std::string& n) const;
  int featureIndex(const std::string& n) const;
  /// "a.x" or "joint:joint1".
  std::string outputName(const Output& o) const;
  /// The model's chi_u (the `value` of each coordinate).
  Eigen::VectorXd uncertaintyValues() const;
  /// Indices into chi_u of the estimated coordinates, in order (the filter's state).
  std::vector<int> estimatedIndices() const;
  /// Fading factor of a group (1 if the group is not listed).
  double fadingFactor(const std::string& group) const;
  /// Simulation truth of chi_u.
  Eigen::VectorXd trueUncertaintyValues() const;
};

/// Checks the cross references and values of a task built through the API; throws
/// ConfigError naming the offending item.
void validateTask(const Task& task);

/// A rule the task breaks: where, as the task file's key path of the offending item
/// ("robot.q0[1]", "constraints[2].weight", "fading.plane"), and what. The one place each rule of
/// the assembled task is written: validateTask throws it, the task file names its line.
struct TaskProblem {
  std::string path, what;
};
/// The first rule the task breaks, if any.
std::optional<TaskProblem> taskProblem(const Task& task);

/// What makes the task's start-up batch (estimator.startup_batch > 0) impossible, or "" if
/// nothing: it estimates static parameters, so every estimated coordinate must be constant and
/// without fading; and a pass needs at least 2 stored cycles per control cycle to catch up.
/// One of taskProblem's rules (path estimator.startup_batch).
std::string startupBatchProblem(const Task& task);

}  // namespace itasc
