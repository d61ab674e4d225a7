#pragma once
// Inverses of 6 x 6 matrices, for the VKC Jacobians J_vkc (MATH.md "Loop closure"): J_vkc^-1
// gives M_q = J_vkc^-1 J_q, M_u = J_vkc^-1 J_u (eq. 20) and the Gauss-Newton steps of the
// consistency step. Fixed size, no allocation, no exceptions.

#include <array>

#include "itasc/kinematics/pose.hpp"

namespace itasc {

/// Gauss-Jordan elimination with partial pivoting on [A | I]. False if a pivot vanishes.
bool invert6(const Matrix6& A, Matrix6& inv);

/// The inverse by 3 x 3 blocks, for a Jacobian with rows [v; w] whose columns `rot` have an
/// invertible angular block: a VKC's three rotations of submotion II (Euler angles), whose
/// angular block is the Euler-rate matrix. With the columns in the order [lin | rot] (`lin`
/// the other three, ascending),
///
///   J = [P Q; R S]  (P, Q linear rows; R, S angular rows),
///   X = Q S^-1,  C = P - X R  (the Schur complement of S: det J = det S det C),
///   J^-1 = [C^-1, -C^-1 X; -S^-1 R C^-1, S^-1 + S^-1 R C^-1 X]  (its rows in [lin | rot] order).
///
/// About 200 multiply-adds, against about 300 and a pivot search per column for Gauss-Jordan.
/// Without pivoting, so only where S and C are both well conditioned: false (inv unspecified)
/// if either has |det| below `min_volume` times the product of its column norms (1 for
/// orthogonal columns; for the Euler-rate matrix of the X-Y-Z sequence it is |cos theta|),
/// and the caller falls back on invert6.
bool invert6ByAngularBlock(const Matrix6& J, const std::array<int, 3>& rot, Matrix6& inv, double min_volume = 1e-6);

}  // namespace itasc
