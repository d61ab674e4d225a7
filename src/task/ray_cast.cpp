#include "itasc/task/ray_cast.hpp"

#include <cmath>

namespace itasc {

std::optional<double> rayPlane(const Eigen::Vector3d& p, const Eigen::Vector3d& u, const Eigen::Vector3d& c,
                               const Eigen::Vector3d& n) {
  const double nu = n.dot(u);
  if (!(nu < -1e-12)) return std::nullopt;  // parallel, or hitting the back of the plane
  const double s = n.dot(c - p) / nu;
  if (!(s > 0) || !std::isfinite(s)) return std::nullopt;
  return s;
}

std::optional<double> rayCylinder(const Eigen::Vector3d& p, const Eigen::Vector3d& u, const Eigen::Vector3d& c,
                                  const Eigen::Vector3d& a, double radius) {
  // Components perpendicular to the axis.
  const Eigen::Vector3d w = (p - c) - (p - c).dot(a) * a;
  const Eigen::Vector3d v = u - u.dot(a) * a;
  const double A = v.squaredNorm(), B = 2.0 * w.dot(v), C = w.squaredNorm() - radius * radius;
  if (C <= 0) return std::nullopt;  // the laser is inside the barrel
  if (A < 1e-18) return std::nullopt;  // beam parallel to the axis
  const double disc = B * B - 4 * A * C;
  if (disc < 0) return std::nullopt;
  const double sq = std::sqrt(disc);
  // Numerically stable roots; both have the same sign since C > 0: take the smaller positive.
  const double qv = -0.5 * (B + (B >= 0 ? sq : -sq));
  const double s1 = qv / A, s2 = C / qv;
  const double s = std::min(s1, s2);
  if (!(s > 0) || !std::isfinite(s)) return std::nullopt;
  return s;
}

}  // namespace itasc
