#pragma once
// Virtual kinematic chains (paper section III-A/B, Fig. 2): o1 -> f1 -> f2 -> o2 through six
// 1-DOF primitive motions grouped into submotions I (o1 -> f1), II (f1 -> f2) and
// III (f2 -> o2), with constant transforms allowed between them. The joint values of the VKC
// are the feature coordinates chi_f (6 per VKC, so that J_f is square: note 7 of the paper).
//
// The feature library:
//  * laser_on_plane (eq. 1-3): o1 on the plane, z along the normal towards the laser;
//      f1 = o1 Tx(x) Ty(y)                     the spot, orientation of o1
//      f2 = f1 Rx(phi) Ry(theta) Rz(psi)       orientation of o2 (the laser)
//      o2 = f2 Tz(-z)                          the laser lies z behind the spot along its beam
//    Euler sequence X-Y-Z about moving axes. A laser perpendicular to the plane has
//    phi = pi, theta = 0: the middle angle is 0, far from its gimbal lock at theta = +-pi/2
//    (which is the beam grazing the plane, a true feature singularity).
//  * laser_on_cylinder (eq. 4-6): o1 on the axis, x along it;
//      f1 = o1 Tx(x) Rx(alpha) Tz(R)           the spot on the surface, z along the outward
//                                              normal, x along the axis
//      f2, o2 as for the plane.
//  * frame_to_frame: o2 relative to o1 as f1 = o1 Tx(x) Ty(y) Tz(z), f2 = f1 Rz(yaw) Ry(pitch)
//    Rx(roll) (Z-Y-X about moving axes, gimbal lock at pitch = +-pi/2), o2 = f2.
//  * custom: any six primitives written by the user.
//  * point_to_point (the worked example of a new kind, docs/design.md): the distance between the
//      origins of o1 and o2, f1 = o1 Rz(yaw) Ry(pitch) (the direction to o2, Z-Y about moving
//      axes), f2 = f1 Tx(d), o2 = f2 Rz(a) Ry(b) Rx(c) (o2's orientation).
// Each kind is one unit (task/feature_kind.hpp, src/task/features/): generic code asks the
// chain's kind, never a type name.

#include <array>
#include <cstdint>
#include <string>

#include "itasc/kinematics/primitive_chain.hpp"

namespace itasc {

class FeatureKind;
const FeatureKind& customKind();  // feature_kind.hpp: the kind of a hand-built VKC

enum class LossPolicy : std::uint8_t { Drop, Hold };

struct VirtualKinematicChain {
  std::string name;
  const FeatureKind* kind = &customKind();  ///< the feature type (feature_kind.hpp); set by its builder
  int o1 = -1, o2 = -1;         ///< object frame indices
  PrimitiveChain chain;         ///< X_O1_O2(chi_f), coordinates 0..5
  std::array<std::string, 6> coordinate_names;
  std::array<int, 6> submotion{};  ///< 1, 2 or 3 (I, II, III) per coordinate
  Vector6 initial = Vector6::Zero();  ///< initial guess of chi_f for the first consistency step
  double radius = 0.0;          ///< laser_on_cylinder: R (m)
  /// When the feature's loop has no physical solution: its constraints and measurements leave
  /// the cycle and the task goes on (Drop; a kind with a re-acquisition extension steers the
  /// sensor back, FeatureKind::recovery), or the robot holds, a controlled stop (Hold).
  LossPolicy on_loss = LossPolicy::Drop;

  /// The kind's task-file name.
  const char* typeName() const;
  /// Index of a coordinate by name, -1 if absent.
  int coordinateIndex(const std::string& name) const;
  /// The three coordinates whose columns of J_vkc carry an invertible angular block, so that
  /// J_vkc is inverted by 3 x 3 blocks (invert6ByAngularBlock): the Euler angles of submotion
  /// II (phi, theta, psi of the lasers; yaw, pitch, roll of frame_to_frame); for a custom VKC
  /// its three rotations if it has exactly three, else {-1, -1, -1} (Gauss-Jordan).
  std::array<int, 3> angularBlock() const;
};

/// Builders of the feature library (throw std::invalid_argument on bad parameters).
VirtualKinematicChain makeLaserOnPlane(std::string name, int o1, int o2);
VirtualKinematicChain makeLaserOnCylinder(std::string name, int o1, int o2, double radius);
VirtualKinematicChain makeFrameToFrame(std::string name, int o1, int o2);
VirtualKinematicChain makePointToPoint(std::string name, int o1, int o2);

}  // namespace itasc
