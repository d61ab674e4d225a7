#pragma once
// Ray casting, the simulated truth of a laser (MATH.md "Simulated laser"), in the task layer
// because the laser feature kinds own their simulated sensor: a ray from the laser origin p
// along its beam u (the z axis of its frame o2) cast on the true surface, independently of
// chi_f and of the loop closure.
//  * plane through c with unit normal n: s = n.(c - p) / (n.u), valid if n.u < 0 and s > 0;
//  * cylinder with axis through c along unit a, radius R: the smallest positive root of
//    |(p + s u - c) - ((p + s u - c).a) a|^2 = R^2, from outside the cylinder.
// No root, a beam from behind the surface, or a distance out of range: no reading.

#include <optional>

#include "itasc/kinematics/pose.hpp"

namespace itasc {

/// Distance along the unit beam u from p to the plane (point c, unit normal n), if hit.
std::optional<double> rayPlane(const Eigen::Vector3d& p, const Eigen::Vector3d& u, const Eigen::Vector3d& c,
                               const Eigen::Vector3d& n);
/// Distance along the unit beam u from p to the cylinder (axis point c, unit axis a, radius R).
std::optional<double> rayCylinder(const Eigen::Vector3d& p, const Eigen::Vector3d& u, const Eigen::Vector3d& c,
                                  const Eigen::Vector3d& a, double radius);

}  // namespace itasc
