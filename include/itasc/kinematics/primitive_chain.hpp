#pragma once
// A primitive chain: a serial product of constant transforms and 1-DOF primitive motions.
//
// One piece of kinematics serves the robot (URDF joints), the uncertain poses of objects
// (eq. 8-10) and the virtual kinematic chains (eq. 1-6):
//
//   X_B_k = X_B_{k-1} * X_{k-1}_Jk * M_k(c[i_k]),
//
// where X_{k-1}_Jk is constant (the URDF <origin>), and M_k is a rotation about, or a
// translation along, the unit axis a_k of the joint frame Jk by the coordinate c[i_k]
// (identity for a fixed segment). Frame k ("the frame after segment k") is the joint frame
// moved by M_k.
//
// Jacobian convention: the column of a moving segment, for a reference point p, expressed in
// the frame the poses are given in (normally the world w), is [a_W x (p - o_W); a_W] for a
// rotation about the axis a_W through the joint origin o_W, and [a_W; 0] for a translation
// along a_W. The twist of the frame rigidly attached at p is J * cdot, with twists [v; w].
//
// Coupled segments (URDF <mimic>): a segment may be driven by multiplier * c[i_k] + offset
// instead of c[i_k]. Its Jacobian column is added, times the multiplier, into column i_k:
// the columns of coupled segments sum. A chain without coupled segments takes the same code
// path as before couplings existed (the evaluation is chosen once per call).

#include <cstdint>
#include <string>
#include <vector>

#include "itasc/kinematics/pose.hpp"

namespace itasc {

enum class MotionType : std::uint8_t { Fixed, Revolute, Prismatic };

/// One segment of a primitive chain.
struct Primitive {
  Pose X_prev_joint;  ///< constant pose of the joint frame in the previous frame
  MotionType type = MotionType::Fixed;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit axis, in the joint frame
  int coordinate = -1;  ///< index into the coordinate vector; -1 for a fixed segment
  double multiplier = 1.0;  ///< coupled segment: M_k is driven by multiplier * c[coordinate] + offset
  double offset = 0.0;

  // Derived when added (speed): axis along +-x, +-y or +-z, and identity origins.
  int axis_index = -1;      ///< 0, 1, 2 for an axis along a coordinate axis, -1 otherwise
  double axis_sign = 1.0;   ///< sign of that axis
  bool origin_rotation_is_identity = true;
  bool origin_is_identity = true;  ///< X_prev_joint is the identity (rotation and translation)
};

/// The model: an immutable list of primitives. Build once (configuration time).
class PrimitiveChain {
 public:
  /// Appends a constant transform.
  void addFixed(const Pose& X_prev_next);
  /// Appends a 1-DOF motion driven by coordinate `coordinate` (>= 0). `axis` need not be unit
  /// but must be non-zero and finite; throws std::invalid_argument otherwise.
  void addMotion(const Pose& X_prev_joint, MotionType type, const Eigen::Vector3d& axis,
                 int coordinate);
  /// The same, driven by multiplier * c[coordinate] + offset (a coupled segment; multiplier and
  /// offset finite, else std::invalid_argument).
  void addCoupledMotion(const Pose& X_prev_joint, MotionType type, const Eigen::Vector3d& axis, int coordinate,
                        double multiplier, double offset);
  /// Appends all segments of `other`.
  void append(const PrimitiveChain& other);

  int size() const { return static_cast<int>(segments_.size()); }
  const Primitive& operator[](int k) const { return segments_[static_cast<std::size_t>(k)]; }
  /// One more than the largest coordinate index used (0 for a constant chain).
  int numCoordinates() const { return num_coordinates_; }
  /// Some segment is coupled (multiplier != 1 or offset != 0).
  bool hasCouplings() const { return has_couplings_; }

 private:
  std::vector<Primitive> segments_;
  int num_coordinates_ = 0;
  bool has_couplings_ = false;
};

/// Workspace for a primitive chain: the pose of every frame after each segment, and the inputs
/// they were computed from (for forwardKinematicsIfChanged).
struct ChainData {
  std::vector<Pose> X_W_frame;  ///< X_W_frame[k]: frame after segment k, in w
  std::vector<double> coordinate_used;  ///< c[coordinate of segment k] at the last evaluation
  Pose base_used;                       ///< X_W_base at the last evaluation
  bool evaluated = false;               ///< X_W_frame holds an evaluation
  explicit ChainData(const PrimitiveChain& chain)
      : X_W_frame(static_cast<std::size_t>(chain.size())), coordinate_used(static_cast<std::size_t>(chain.size()), 0.0) {}
  ChainData() = default;
};

/// Forward kinematics: fills data.X_W_frame for coordinates `c` (size >= numCoordinates())
/// given the pose of the chain's base in w. No allocation. Returns the last frame's pose
/// (X_W_base itself for an empty chain).
Pose forwardKinematics(const PrimitiveChain& chain, const double* c, const Pose& X_W_base,
                       ChainData& data);

/// The same, skipped where the inputs (X_W_base and the chain's coordinates) equal, bit for
/// bit, those of data's last evaluation: an object chain whose base link and uncertainty
/// coordinates did not move (a plane on the world between the estimator's updates, a laser's
/// mounting between two closures at the same q). Same result as forwardKinematics.
Pose forwardKinematicsIfChanged(const PrimitiveChain& chain, const double* c, const Pose& X_W_base, ChainData& data);

/// Adds sign * (Jacobian column of each moving segment 0..last) to column `coordinate` of J,
/// for reference point p_W (expressed in w). Columns of J must exist for every coordinate.
/// Precondition: forwardKinematics was called with the same coordinates. No allocation.
void addJacobian(const PrimitiveChain& chain, const ChainData& data, int last,
                 const Eigen::Vector3d& p_W, double sign, Eigen::Ref<Matrix6X> J);

}  // namespace itasc
