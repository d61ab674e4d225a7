#include "itasc/kinematics/primitive_chain.hpp"

#include <cmath>
#include <stdexcept>

namespace itasc {

namespace {

bool isIdentity(const Eigen::Matrix3d& R) { return (R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() == 0.0; }

}  // namespace

void PrimitiveChain::addFixed(const Pose& X_prev_next) {
  Primitive s;
  s.X_prev_joint = X_prev_next;
  s.type = MotionType::Fixed;
  s.origin_rotation_is_identity = isIdentity(X_prev_next.R);
  s.origin_is_identity = s.origin_rotation_is_identity && X_prev_next.p.isZero(0.0);
  segments_.push_back(s);
}

void PrimitiveChain::addMotion(const Pose& X_prev_joint, MotionType type, const Eigen::Vector3d& axis,
                               int coordinate) {
  if (type == MotionType::Fixed) {
    addFixed(X_prev_joint);
    return;
  }
  if (!axis.allFinite() || axis.norm() < 1e-12)
    throw std::invalid_argument("primitive axis must be finite and non-zero");
  if (coordinate < 0) throw std::invalid_argument("primitive coordinate index must be >= 0");
  Primitive s;
  s.X_prev_joint = X_prev_joint;
  s.type = type;
  s.axis = axis.normalized();
  s.coordinate = coordinate;
  s.origin_rotation_is_identity = isIdentity(X_prev_joint.R);
  s.origin_is_identity = s.origin_rotation_is_identity && X_prev_joint.p.isZero(0.0);
  for (int i = 0; i < 3; ++i) {
    if (std::abs(std::abs(s.axis[i]) - 1.0) == 0.0) {
      s.axis_index = i;
      s.axis_sign = s.axis[i] > 0 ? 1.0 : -1.0;
    }
  }
  segments_.push_back(s);
  if (coordinate + 1 > num_coordinates_) num_coordinates_ = coordinate + 1;
}

void PrimitiveChain::addCoupledMotion(const Pose& X_prev_joint, MotionType type, const Eigen::Vector3d& axis,
                                      int coordinate, double multiplier, double offset) {
  if (!std::isfinite(multiplier) || !std::isfinite(offset))
    throw std::invalid_argument("coupled primitive: multiplier and offset must be finite");
  addMotion(X_prev_joint, type, axis, coordinate);
  if (type == MotionType::Fixed || (multiplier == 1.0 && offset == 0.0)) return;  // an ordinary segment
  segments_.back().multiplier = multiplier;
  segments_.back().offset = offset;
  has_couplings_ = true;
}

void PrimitiveChain::append(const PrimitiveChain& other) {
  for (const Primitive& s : other.segments_) {
    segments_.push_back(s);
    if (s.coordinate + 1 > num_coordinates_) num_coordinates_ = s.coordinate + 1;
  }
  has_couplings_ = has_couplings_ || other.has_couplings_;
}

namespace {

// The value driving segment s: c[coordinate], or multiplier * c[coordinate] + offset where the
// chain has couplings (kCoupled is chosen once per call, so a chain without couplings runs the
// plain code).
template <bool kCoupled>
inline double drive(const Primitive& s, const double* c) {
  if constexpr (kCoupled)
    return s.multiplier * c[s.coordinate] + s.offset;
  else
    return c[s.coordinate];
}

template <bool kCoupled>
[[gnu::always_inline]] inline Pose forwardKinematicsOf(const PrimitiveChain& chain, const double* c, const Pose& X_W_base, ChainData& data) {
  Pose X = X_W_base;
  const int n = chain.size();
  for (int k = 0; k < n; ++k) {
    const Primitive& s = chain[k];
    // X_W_joint = X_W_prev * X_prev_joint
    if (!s.origin_is_identity) {
      X.p.noalias() += X.R * s.X_prev_joint.p;
      if (!s.origin_rotation_is_identity) X.R = (X.R * s.X_prev_joint.R).eval();
    }
    if (s.type == MotionType::Revolute) {
      const double q = drive<kCoupled>(s, c);
      if (s.axis_index >= 0) {
        rightMultiplyAxisRotation(X.R, s.axis_index, std::cos(q), s.axis_sign * std::sin(q));
      } else {
        X.R = (X.R * rotationAbout(s.axis, q)).eval();
      }
    } else if (s.type == MotionType::Prismatic) {
      if (s.axis_index >= 0)
        X.p += (s.axis_sign * drive<kCoupled>(s, c)) * X.R.col(s.axis_index);
      else
        X.p.noalias() += X.R * (s.axis * drive<kCoupled>(s, c));
    }
    data.X_W_frame[static_cast<std::size_t>(k)] = X;
  }
  return X;
}

template <bool kCoupled>
[[gnu::always_inline]] inline void addJacobianOf(const PrimitiveChain& chain, const ChainData& data, int last, const Eigen::Vector3d& p_W,
                   double sign, Eigen::Ref<Matrix6X>& J) {
  for (int k = 0; k <= last; ++k) {
    const Primitive& s = chain[k];
    if (s.type == MotionType::Fixed) continue;
    const Pose& X = data.X_W_frame[static_cast<std::size_t>(k)];
    // The axis is invariant under its own motion: a_W = R_W_frame * a = R_W_joint * a.
    Eigen::Vector3d a_W;
    if (s.axis_index >= 0)
      a_W = s.axis_sign * X.R.col(s.axis_index);
    else
      a_W.noalias() = X.R * s.axis;
    // d(segment value)/dc = multiplier: a coupled segment's column, scaled, sums into its coordinate's.
    double w = sign;
    if constexpr (kCoupled) w *= s.multiplier;
    auto col = J.col(s.coordinate);
    if (s.type == MotionType::Revolute) {
      // A rotation leaves the joint origin in place: o_W = origin of frame k.
      col.head<3>() += w * a_W.cross(p_W - X.p);
      col.tail<3>() += w * a_W;
    } else {
      col.head<3>() += w * a_W;
    }
  }
}

}  // namespace

Pose forwardKinematics(const PrimitiveChain& chain, const double* c, const Pose& X_W_base,
                       ChainData& data) {
  return chain.hasCouplings() ? forwardKinematicsOf<true>(chain, c, X_W_base, data)
                              : forwardKinematicsOf<false>(chain, c, X_W_base, data);
}

Pose forwardKinematicsIfChanged(const PrimitiveChain& chain, const double* c, const Pose& X_W_base, ChainData& data) {
  const int n = chain.size();
  bool same = data.evaluated && data.base_used.p == X_W_base.p && data.base_used.R == X_W_base.R;
  for (int k = 0; same && k < n; ++k)
    if (chain[k].coordinate >= 0) same = data.coordinate_used[static_cast<std::size_t>(k)] == c[chain[k].coordinate];
  if (same) return n > 0 ? data.X_W_frame[static_cast<std::size_t>(n - 1)] : X_W_base;
  const Pose X = forwardKinematics(chain, c, X_W_base, data);
  for (int k = 0; k < n; ++k)
    if (chain[k].coordinate >= 0) data.coordinate_used[static_cast<std::size_t>(k)] = c[chain[k].coordinate];
  data.base_used = X_W_base;
  data.evaluated = true;
  return X;
}

void addJacobian(const PrimitiveChain& chain, const ChainData& data, int last, const Eigen::Vector3d& p_W,
                 double sign, Eigen::Ref<Matrix6X> J) {
  if (chain.hasCouplings())
    addJacobianOf<true>(chain, data, last, p_W, sign, J);
  else
    addJacobianOf<false>(chain, data, last, p_W, sign, J);
}

}  // namespace itasc
