#pragma once
// Closed-form consistency step of the laser features (paper eq. 1-6, section V): the position
// loop of laser_on_plane and laser_on_cylinder solved directly, a ray-surface intersection and
// an X-Y-Z Euler extraction, where Gauss-Newton (loop_closure.hpp) would iterate to the same
// solution.
//
// In o1 (the surface's frame) the laser o2 has origin p and beam direction d = the z axis of
// o2; the spot lies z ahead of the laser along its beam (o2 = f2 Tz(-z), so f2 = o2 Tz(z)):
//  * plane (z of o1 along the normal, towards the laser): the spot s = p + z d meets s_z = 0,
//    z = -p_z / d_z; x = s_x, y = s_y; f1 has o1's orientation, so R_f1_o2 = R_o1_o2.
//  * cylinder (x of o1 along the axis, radius R): |(p + z d)_yz| = R, a z^2 + 2 b z + c = 0
//    with a = d_y^2 + d_z^2, b = p_y d_y + p_z d_z, c = p_y^2 + p_z^2 - R^2; the beam enters
//    the surface at the smaller root z = (-b - sqrt(b^2 - a c)) / a (written without
//    cancellation); x = s_x, and (s_y, s_z) = R (-sin alpha, cos alpha) since
//    f1 = o1 Tx(x) Rx(alpha) Tz(R); R_f1_o2 = Rx(alpha)^T R_o1_o2.
//  * X-Y-Z Euler angles (moving axes) of R_f1_o2 = Rx(phi) Ry(theta) Rz(psi) = M:
//    sin theta = M02, cos theta (-sin phi, cos phi) = (M12, M22),
//    cos theta (-sin psi, cos psi) = (M01, M00).
//    Of the two branches (cos theta > 0, and (phi + pi, pi - theta, psi + pi)) and of the turns
//    by 2 pi, the solution nearest the previous chi_f is taken (max-norm over the three angles):
//    the one Gauss-Newton reaches from there.
// The front face is met by construction: d_z = cos phi cos theta < 0 on the plane, and on the
// cylinder the normal (0, -sin alpha, cos alpha) has n.d = -sqrt(b^2 - a c) / R < 0 at the
// entering root (seesFrontFace, the laser kinds' front-face rule).
//
// The VKC's frames are then written from these cosines and sines (no trigonometric call but the
// atan2 of each angle), exactly as forwardKinematics composes them, and the residual is that of
// the frames so built: the result is checked as a Gauss-Newton one is.

#include "itasc/task/loop_closure.hpp"

namespace itasc {

/// The closed-form consistency step of a laser feature (a laser_on_plane or laser_on_cylinder kind). Precondition: d.X_W_O1 and
/// d.X_W_O2 at the current (q, chi_u). On success fills d.chif, d.vkc's frames, d.X_W_O2_vkc and
/// d.residual (<= tolerance) and returns true. Returns false, with d.chif unchanged, where the
/// closed form does not apply and the caller iterates instead: the beam misses the surface's
/// front face in front of the laser (or a non-finite input), the Euler sequence is within
/// |cos theta| < 1e-6 of its gimbal lock (the grazing beam), or the residual of the built frames
/// exceeds `tolerance`. With d.closed_form_angles cleared the angles of chi_f (the Euler
/// angles; alpha on a cylinder) keep their values, and the branch is that of the previous
/// theta: only their cosines and sines, in the frames, are new. No allocation, no exception.
[[nodiscard]] bool closeLaserLoop(const VirtualKinematicChain& f, double tolerance, LoopData& d);

/// J_vkc and J_vkc^-1 of a laser feature in closed form, from the VKC's frames (d.vkc, after
/// closeLaserLoop or forwardKinematics at d.chif), in w about the origin p of o2, as
/// vkcJacobian and invert6 would give them. With n the surface normal at the spot (z of f1),
/// d the beam (z of o2), z = chi_f[5] and (v, w) the twist of o2 relative to o1:
///   z row        zdot = -(n.v + z (d x n).w) / (n.d)          (the spot stays on the surface)
///   spot         sdot = v + d zdot + z (w x d),  so u.sdot = [u; z (d x u)].(v, w) + (u.d) zdot
///   plane        xdot = e1.sdot, ydot = e2.sdot                (e1, e2: x, y of o1)
///   cylinder     xdot = e1.sdot, alphadot = -(y_f1.sdot) / R   (e1: the axis)
///   Euler rates  w = alphadot e1 + a1 phidot + a2 thetadot + a3 psidot (no alpha on the plane),
///                with a1, a2, a3 the axes of phi, theta, psi: phidot = b1.(w - alphadot e1), ...
///                where b1 = a2 x a3 / D, b2 = a3 x a1 / D, b3 = a1 x a2 / D, D = a1.(a2 x a3)
///                (= cos theta) is the reciprocal basis; on the cylinder a1 = e1.
/// False (J_vkc, J_vkc^-1 unspecified) where |n.d| or |D| is below 1e-12: the caller inverts
/// numerically, and reports the singularity.
[[nodiscard]] bool laserJacobians(const VirtualKinematicChain& f, LoopData& d);

/// The coordinates of chi_f that closeLaserLoop writes as angles (bit i: coordinate i), those
/// it leaves as they were with d.closed_form_angles cleared: phi, theta, psi, and alpha on a
/// cylinder.
std::uint8_t laserAngleCoordinates(const VirtualKinematicChain& f);

/// The distance coordinate z = chi_f[5] alone, from d.X_W_O1 and d.X_W_O2 (objectPoses at the
/// current (q, chi_u)): the ray-surface intersection of closeLaserLoop, without the spot, the
/// Euler angles, the frames or the residual check. NaN where closeLaserLoop's intersection
/// fails (the beam misses the surface's front face ahead of the laser, or leaves the plane).
/// For an estimator's evaluations at many points that read the distance only (the particle
/// filter's particles). No allocation, no exception.
double laserDistance(const VirtualKinematicChain& f, const LoopData& d);

/// The z row of J_vkc^-1 alone, -[n; z (d x n)] / (n.d) (see laserJacobians): what the distance
/// reading's H needs. False where |n.d| <= 1e-12 (the beam grazes the surface).
[[nodiscard]] bool laserDistanceRow(const VirtualKinematicChain& f, const LoopData& d, Vector6& row);

}  // namespace itasc
