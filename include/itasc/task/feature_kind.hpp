#pragma once
// A feature type as one unit (ARCHITECTURE.md, second wave): everything that generic code needs
// to know about a kind of virtual kinematic chain is asked of its FeatureKind, never switched on
// a type name. A kind holds
//   * its VKC (read from the task file through a FeatureReader, or built by its builder), its
//     coordinate names and defaults, and its task-file keys;
//   * its closed-form loop closure and Jacobians, where it has them (else Gauss-Newton);
//   * the coordinates that closure writes as angles;
//   * its physical validity (front face, spot behind the sensor);
//   * its simulated sensor (ray casting on the true surface), if it has one;
//   * the text `describe` shows.
// Adding a feature type is one file under src/task/features/ and one line in
// src/task/feature_kinds.def (docs/design.md, "A new feature type": point_to_point).
//
// Kinds are stateless singletons: a VirtualKinematicChain points at its kind.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "itasc/kinematics/pose.hpp"
#include "itasc/task/virtual_kinematic_chain.hpp"

namespace itasc {

struct LoopData;

/// What a kind reads of its task-file entry (implemented by the task-file loader, which names
/// the file, line and key in its errors). Every method throws ConfigError on bad input.
class FeatureReader {
 public:
  virtual ~FeatureReader() = default;
  virtual bool has(const char* key) const = 0;
  /// A required positive finite number.
  virtual double positive(const char* key) const = 0;
  /// A required sequence of exactly n names / numbers.
  virtual std::vector<std::string> names(const char* key, std::size_t n) const = 0;
  virtual std::vector<double> numbers(const char* key, std::size_t n) const = 0;
  /// A required primitive chain (the task file's `frame:` syntax), with `coordinate(name)` the
  /// index of a named coordinate (-1: unknown).
  virtual PrimitiveChain chain(const char* key, const std::function<int(const std::string&)>& coordinate) const = 0;
  /// Fails at `key` (or at the entry, for nullptr) with `what`.
  [[noreturn]] virtual void fail(const char* key, const std::string& what) const = 0;
  /// Fails at element i of the sequence `key`.
  [[noreturn]] virtual void failAt(const char* key, std::size_t i, const std::string& what) const = 0;
};

/// The simulated sensor's reading of one feature at the true poses: the distance along its
/// beam, the spot in w and its two coordinates on the true surface.
struct SensedSpot {
  double distance = 0;
  Eigen::Vector3d spot_W = Eigen::Vector3d::Zero();
  Eigen::Vector2d surface = Eigen::Vector2d::Zero();
};

/// Re-acquisition of a lost loop (docs/design.md "When a loop breaks"): where the loop has no
/// physical solution (a beam that misses its surface, or meets it from behind), a scalar output
/// y_r of the pose of o2 relative to o1, continuous where the loop closes, and its gradient g:
///   ydot_r = g . [v; w],   [v; w] the twist of o2 relative to o1, in w, about o2's origin
/// (the convention of J_q, loop_closure.hpp), so that its row is A_r = g^T J_q and its B term
/// -g^T J_u chiudot. Driving y_r to `target` brings the loop back to a physical solution with
/// margin.
struct RecoveryOutput {
  double value = 0.0;
  double target = 0.0;
  Vector6 gradient = Vector6::Zero();
};

class FeatureKind {
 public:
  virtual ~FeatureKind() = default;
  /// The task file's `type`.
  virtual const char* name() const = 0;
  /// Task-file keys besides type, o1, o2 and initial.
  virtual std::vector<const char*> keys() const { return {}; }
  /// The VKC of feature `name` between objects o1 and o2 from its task-file entry.
  virtual VirtualKinematicChain read(std::string name, int o1, int o2, const FeatureReader& r) const = 0;
  /// What `describe` adds after the objects (e.g. ", radius 0.285").
  virtual std::string describeParameters(const VirtualKinematicChain&) const { return ""; }

  /// Outputs derived from the feature's coordinates, y = h(chi_f), beside the coordinates
  /// themselves (task file: `<feature>.<name>`, e.g. a laser's `incidence`): their names.
  /// Configuration time.
  virtual std::vector<const char*> derivedOutputs() const { return {}; }
  /// The coordinates derived output `index` reads (bit i: coordinate i): the rows of M_q and
  /// M_u that its row needs.
  virtual std::uint8_t derivedInputs(int /*index*/) const { return 0; }
  /// Derived output `index` at chi_f: its value and its gradient dh/dchi_f (zero in the
  /// coordinates it does not read), so that its row is A = (dh/dchi_f)^T M_q and its B term
  /// -(dh/dchi_f)^T M_u chiudot. In the cycle: no allocation, no exceptions.
  virtual void derivedOutput(const VirtualKinematicChain&, int /*index*/, const Vector6& /*chif*/, double& value,
                             Vector6& gradient) const {
    value = 0.0;
    gradient.setZero();
  }

  /// The three coordinates whose columns of J_vkc carry an invertible angular block (J_vkc by
  /// 3 x 3 blocks), or {-1, -1, -1}. Default: the VKC's three rotations if it has exactly three.
  virtual std::array<int, 3> angularBlock(const VirtualKinematicChain& f) const;

  /// Closed form of the consistency step and of J_vkc, J_vkc^-1 (loop_closure.hpp). Where
  /// closeLoop returns false, Gauss-Newton decides.
  virtual bool hasClosedForm() const { return false; }
  virtual bool closeLoop(const VirtualKinematicChain&, double /*tolerance*/, LoopData&) const { return false; }
  virtual bool jacobians(const VirtualKinematicChain&, LoopData&) const { return false; }
  /// Where the rows of J_vkc^-1 asked for (bit i: row i) are one row the kind computes alone in
  /// closed form: writes its index and the row, and returns 1 (0: the row is singular, -1: not
  /// applicable, compute J_vkc^-1 whole).
  virtual int inverseRow(const VirtualKinematicChain&, const LoopData&, std::uint8_t /*rows*/, int& /*index*/,
                         Vector6& /*row*/) const {
    return -1;
  }
  /// The coordinates the closed form writes as angles (bit i: coordinate i).
  virtual std::uint8_t angleCoordinates(const VirtualKinematicChain&) const { return 0; }

  /// Physical validity of a closed loop: the sensor sees the surface's front face.
  virtual bool seesFrontFace(const VirtualKinematicChain&, const Vector6&) const { return true; }
  /// The spot lies behind the sensor.
  virtual bool spotBehindSensor(const VirtualKinematicChain&, const Vector6&) const { return false; }
  /// What makes the closed loop unphysical, in words ("" if nothing).
  virtual std::string physicalProblem(const VirtualKinematicChain&, const Vector6&) const { return ""; }

  /// The recovery output at the robot-side poses of o1 and o2 (RecoveryOutput); false where the
  /// kind has none, or none applies there (the feature is then dropped until its loop closes).
  virtual bool recovery(const VirtualKinematicChain&, const Pose& /*X_W_O1*/, const Pose& /*X_W_O2*/,
                        RecoveryOutput&) const {
    return false;
  }
  /// The re-entry test of a lost feature (the hysteresis against chattering): whether the spot
  /// at `target` (chi_f with the targets of the feature's constraints in their coordinates) lies
  /// in view of the sensor at o2, with margin. True for kinds without a sensor.
  virtual bool targetInView(const VirtualKinematicChain&, const Pose& /*X_W_O1*/, const Pose& /*X_W_O2*/,
                            const Vector6& /*target*/) const {
    return true;
  }

  /// The simulated sensor: the coordinate of chi_f it measures (-1: none) and its reading at the
  /// true poses of o1 and o2 (false: the beam misses the surface).
  virtual int sensedCoordinate() const { return -1; }
  virtual bool sense(const VirtualKinematicChain&, const Pose& /*X_W_O1*/, const Pose& /*X_W_O2*/, SensedSpot&) const {
    return false;
  }
  /// The length per unit of coordinate c on the sensed spot's surface (1 for a length, R for an
  /// angle about a cylinder's axis), 0 if c is not a surface coordinate of the spot.
  virtual double surfaceScale(const VirtualKinematicChain&, int /*c*/) const { return 0.0; }
};

/// Every registered kind, in registration order.
const std::vector<const FeatureKind*>& featureKinds();
/// The kind of a task-file type name, nullptr if none.
const FeatureKind* findFeatureKind(const std::string& name);
/// "laser_on_plane, laser_on_cylinder, ..." for error messages.
std::string featureKindNames();

// The shipped kinds (src/task/features/).
const FeatureKind& laserOnPlaneKind();
const FeatureKind& laserOnCylinderKind();
const FeatureKind& frameToFrameKind();
const FeatureKind& customKind();
const FeatureKind& pointToPointKind();

}  // namespace itasc
