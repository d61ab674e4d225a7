#pragma once
// Loop closure of one virtual kinematic chain (eq. 16, 19, 20; MATH.md "Loop closure").
//
// Two ways to o2:  robot side  X_W_O2 = X_W_L2(q) X_L2_O2(chi_u)
//                  VKC side    X_W_O2 = X_W_L1(q) X_L1_O1(chi_u) X_O1_O2(chi_f)
// At velocity level, with every twist expressed in w about the origin p of o2:
//
//   J_q qdot + J_f chifdot + J_u chiudot = 0,
//   J_q = J_L2(p) - J_L1(p),   J_f = -J_vkc,   J_u = J_mount2(p) - J_mount1(p),
//
// where J_L is the robot Jacobian of a point rigidly attached to link L, J_mount the columns
// of the object chains' primitives, and J_vkc the Jacobian of the VKC's primitives. Hence
// chifdot = J_vkc^-1 (J_q qdot + J_u chiudot) (eq. 20): we store M_q = J_vkc^-1 J_q and
// M_u = J_vkc^-1 J_u.
//
// The consistency step (section V) solves chi_f from (q, chi_u) by Gauss-Newton:
// chi_f += J_vkc^-1 e, with e the pose error from the VKC's o2 to the robot's o2.

#include "itasc/task/feature_kind.hpp"
#include "itasc/task/task.hpp"

namespace itasc {

enum class LoopStatus : std::uint8_t {
  Converged,     ///< residual below tolerance, J_f well conditioned
  NearSingular,  ///< converged, but J_f's reciprocal condition number is below degraded_rcond
  NotConverged,  ///< iteration cap reached with a small residual (< no_solution_residual): degraded
  NoSolution,    ///< iteration cap reached far from closure, e.g. a laser beam that misses its
                 ///< surface, or a laser loop closed on the surface's back face (see
                 ///< seesFrontFace): no physical solution; chi_f kept at its previous value: failed
  Singular,      ///< J_f singular (feature singularity, e.g. gimbal lock, grazing beam): failed
  NonFinite,     ///< a non-finite input or result: chi_f kept at its previous value: failed
};
const char* toString(LoopStatus s);
inline bool isFailure(LoopStatus s) {
  return s == LoopStatus::Singular || s == LoopStatus::NonFinite || s == LoopStatus::NoSolution;
}

/// A loop can close geometrically also where it is not physical: a laser's beam meets its
/// surface from behind (the far side of a barrel, the back of a plane, or behind the laser).
/// The feature's kind decides (FeatureKind::seesFrontFace): a laser needs the spot in front of
/// it (z > 0) and the beam (z of f2) against the outward normal (z of f1), cos(phi) cos(theta)
/// < 0 for the X-Y-Z sequence of submotion II. Always true for the other shipped kinds.
bool seesFrontFace(const VirtualKinematicChain& f, const Vector6& chif);

/// Physical validity of a feature's closed loop, asked by generic code instead of a type:
/// the spot lies behind the sensor (a laser's distance z <= 0, or not finite); false for
/// features without a sensor along a beam.
bool spotBehindSensor(const VirtualKinematicChain& f, const Vector6& chif);
/// What makes a closed loop unphysical, in words for an error message ("" if nothing).
std::string physicalProblem(const VirtualKinematicChain& f, const Vector6& chif);
/// A loop closed where a task can start or an estimate can be used: converged (possibly near a
/// singularity) and its spot not behind its sensor.
bool closedPhysically(const VirtualKinematicChain& f, LoopStatus s, const Vector6& chif);
/// The coordinates of chi_f that the feature's closed-form closure writes as angles (bit i:
/// coordinate i), which it may leave as they were (LoopData::closed_form_angles); 0 for a
/// feature closed by Gauss-Newton.
std::uint8_t closedFormAngleCoordinates(const VirtualKinematicChain& f);

/// Workspace of one VKC's loop. Allocated once (configuration), reused each cycle.
struct LoopData {
  ChainData o1, o2, vkc;
  Vector6 chif = Vector6::Zero();
  Pose X_W_O1, X_W_O2, X_W_O2_vkc;  ///< o1; o2 robot side; o2 VKC side
  Matrix6 J_vkc = Matrix6::Zero();
  Matrix6 Jinv = Matrix6::Zero();  ///< J_vkc^-1 of the last loopJacobians (or fresh step)
  bool jinv_valid = false;         ///< Jinv may serve as the chord of the next consistency step
  Matrix6X Jq, Ju, Mq, Mu;  ///< 6 x n, 6 x n_u
  double rcond = 0.0;       ///< reciprocal condition number of J_vkc in the 1-norm
  double residual = 0.0;    ///< |e| after the last consistency step (m and rad mixed, inf-norm)
  int iterations = 0;
  std::array<int, 3> angular_block;  ///< the VKC's angularBlock(): how J_vkc is inverted
  bool closed_form;  ///< a laser feature with consistency.closed_form: makeConsistent solves in closed form
  /// The rows of M_q and M_u that loopJacobians computes (bit i: coordinate i of chi_f), all by
  /// default: m_rows for LoopParts::All, h_rows (of M_u) for LoopParts::UncertaintyOnly. A user
  /// of the loop that reads only some rows may narrow them (the Controller, for a loop closed in
  /// closed form, which needs no warm start: its constraints' coordinates for A and B, its
  /// measurements' for H); the other rows are then left as they were. With h_rows the distance z
  /// alone, a laser loop's UncertaintyOnly call computes J_u and that row only, by
  /// laserDistanceRow: no J_vkc, inverse or rcond, so it reports Singular only where the beam
  /// grazes the surface (|n.d| <= 1e-12) and never NearSingular; the LoopParts::All call after
  /// the update reports both from the rcond, as before, and Jinv is that call's.
  std::uint8_t m_rows = 0x3F;
  std::uint8_t h_rows = 0x3F;
  /// closeLaserLoop writes the angles of chi_f (the Euler angles, and alpha on a cylinder). A
  /// user that closes the loop again before anything reads them (the Controller's closure
  /// before the estimator's update, where no measurement reads an angle: the update reads the
  /// measured coordinates and the Jacobians) may clear it: those coordinates then keep their
  /// previous values, which still choose the branch next time.
  bool closed_form_angles = true;
  std::array<double, 8> angle_cs{};  ///< cos, sin of alpha, phi, theta, psi at the last closed form
  std::array<double, 4> angle_ref{};  ///< the chi_f[1..4] it wrote with them
  int angle_steps = -1;  ///< closed forms since the angles were last computed by atan2 (-1: never)

  LoopData(const Task& task, int feature);
};

/// Robot-side and VKC-side poses for the current chi_f; fills X_W_O1, X_W_O2, X_W_O2_vkc and
/// the chain workspaces. Precondition: forwardKinematics(robot) at q. No allocation.
void loopPoses(const Task& task, int feature, const RobotData& robot, const Eigen::VectorXd& chiu, LoopData& d);

/// J_vkc (6x6) at the current poses, reference point p = origin of the VKC-side o2, in w.
void vkcJacobian(const Task& task, int feature, LoopData& d);

/// The consistency step: chi_f of the position loop with (q, chi_u) fixed. For a laser feature
/// (d.closed_form) in closed form, closeLaserLoop (laser_closure.hpp), d.iterations = 0; where
/// that does not apply (no front-face solution, gimbal lock) and for every other VKC,
/// makeConsistentIteratively. No allocation.
/// `max_iterations` > 0 overrides task.consistency.max_iterations (a first closure from the
/// features' initial guesses, at configuration time, may need more).
[[nodiscard]] LoopStatus makeConsistent(const Task& task, int feature, const RobotData& robot,
                                        const Eigen::VectorXd& chiu, LoopData& d, int max_iterations = 0);

/// A laser feature's distance reading chi_f[5] at (q, chi_u) by the ray-surface intersection
/// alone (laserDistance, laser_closure.hpp), the poses of o1 and o2 written into d (chi_f is
/// not). NaN where the beam has no physical intersection. Precondition: forwardKinematics at q,
/// a laser feature (laser_on_plane or laser_on_cylinder).
double laserDistanceAt(const Task& task, int feature, const RobotData& robot, const Eigen::VectorXd& chiu, LoopData& d);


/// The consistency step by Newton iterations on the position loop, warm started from d.chif.
/// While the correction shrinks fast it reuses the last J_vkc^-1 as the chord (the warm start
/// is within O(|dq|^2) of the solution, so one or two chord steps reach 1e-12 without a new
/// Jacobian); otherwise a fresh J_vkc and its inverse. Bounded by
/// task.consistency.max_iterations. No allocation.
[[nodiscard]] LoopStatus makeConsistentIteratively(const Task& task, int feature, const RobotData& robot,
                                                   const Eigen::VectorXd& chiu, LoopData& d, int max_iterations = 0);

/// Which parts loopJacobians computes: the estimator's linearisation needs only M_u (and
/// J_vkc^-1); the controller's A needs M_q too.
enum class LoopParts : std::uint8_t { All, UncertaintyOnly };

/// J_q, J_u, J_vkc and its inverse, M_q = J_vkc^-1 J_q, M_u = J_vkc^-1 J_u at the current
/// state (J_q and M_q left as they were for LoopParts::UncertaintyOnly; of M_q and M_u only the
/// rows in d.m_rows).
/// Precondition: loopPoses (or makeConsistent) at the same state. No allocation.
[[nodiscard]] LoopStatus loopJacobians(const Task& task, int feature, const RobotData& robot, LoopData& d,
                                       LoopParts parts = LoopParts::All);

/// The recovery output of a feature whose loop has no physical solution (FeatureKind::recovery,
/// docs/design.md "When a loop breaks") at the robot-side poses d.X_W_O1, d.X_W_O2 (current
/// after makeConsistent at (q, chi_u), whatever it returned), and its rows
///   aq = g^T J_q,  au = g^T J_u,   J_q = J_L2(p) - J_L1(p), J_u = J_mount2(p) - J_mount1(p)
/// about the robot-side origin p of o2 (jq: 6 x n, ju: 6 x n_u scratch; aq: n, au: n_u), so
/// that ydot_r = aq.qdot + au.chiudot. False where the kind has none there. No allocation.
[[nodiscard]] bool recoveryRows(const Task& task, int feature, const RobotData& robot, const LoopData& d, RecoveryOutput& r,
                                Matrix6X& jq, Matrix6X& ju, Eigen::VectorXd& aq, Eigen::VectorXd& au);

}  // namespace itasc
