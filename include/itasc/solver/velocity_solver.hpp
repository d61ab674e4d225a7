#pragma once
// The velocity solver (eq. 21-25; MATH.md "Control"): A qdot = b, b = ydot_d + K_p (y_d - y)
// + B chiudot, solved per priority level by weighted damped least squares.
//
// Within a level, with joint weights W_q and constraint weights W_y (both diagonal, > 0),
//
//   min ||W_y^1/2 (A qdot - b)||^2 + lambda^2 ||W_q^1/2 qdot||^2
//   qdot = W_q^-1 A^T (A W_q^-1 A^T + lambda^2 W_y^-1)^-1 b,
//
// computed in scaled coordinates x = W_q^1/2 qdot with A^ = W_y^1/2 A W_q^-1/2, b^ = W_y^1/2 b,
// from the eigen-decomposition (cyclic Jacobi, allocation-free) of the small m x m matrix
// A~ A~^T, or, for a level with more rows than joints, of the n x n normal matrix A~^T A~ (the
// same non-zero eigenvalues s_i^2: the smaller of the two is decomposed). lambda -> 0 gives the
// weighted pseudoinverse A_W^# of eq. 24: W_q selects among the solutions of an
// under-constrained level, W_y sets the compromise of an over-constrained one.
//
// Active rows: each solve may take a mask of the rows that count (constraints of a feature
// that was dropped are inactive). An inactive row takes no part in its level: it costs no
// work, and the level's sigma_min and damping are those of its active rows, so the result is
// that of the problem built without the row.
//
// Damping phases in smoothly as the smallest singular value sigma_min of the level's weighted
// matrix (among its min(m, remaining DOF) largest) falls below `damping_threshold`:
//   lambda^2 = max_damping^2 (1 - (sigma_min / damping_threshold)^2).
//
// Priorities are strict: level k solves A~_k = A^_k N_{k-1} on r_k = b^_k - A^_k x_{k-1},
// x_k = x_{k-1} + A~_k^#(lambda) r_k, and N_k = N_{k-1} - A~_k^+ A~_k (exact projector, from
// the singular values above rank_tolerance). A lower level cannot change A^_j x for j < k.
//
// Fast path: where a level's G = A~ A~^T minus (damping threshold)^2 I is positive definite
// (one Cholesky factorisation decides it), sigma_min exceeds the threshold, there is no damping
// and full rank, and the level is solved by Cholesky instead of the eigen-decomposition: the
// same x and N to rounding (SolverOptions::cholesky_fast_path, on by default).
//
// Joint-velocity limits: if any |qdot_i| exceeds its limit, all of qdot is scaled by one
// factor s < 1 (the direction is kept).

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "itasc/solver/solver_options.hpp"

namespace itasc {

enum class SolverStatus : std::uint8_t {
  Ok,        ///< every level solved exactly, no damping, no scaling
  Degraded,  ///< usable: damping active, a level not fully achievable, or velocity scaled
  Failed,    ///< no usable command (non-finite input); qdot is zero
};
const char* toString(SolverStatus s);

struct SolveReport {
  SolverStatus status = SolverStatus::Ok;
  bool damped = false;          ///< damping active on some level
  bool level_not_achieved = false;
  bool scaled = false;          ///< joint-velocity limit scaling applied
  double scale = 1.0;           ///< the common factor applied to qdot
  double sigma_min = 0.0;       ///< smallest sigma_min over the levels (see sigma_min_bounded)
  /// True if some level took the well-conditioned fast path: its sigma_min is known only to
  /// exceed damping_threshold, and counts as damping_threshold in sigma_min.
  bool sigma_min_bounded = false;
  int worst_level = 0;          ///< priority of the first level not achieved (0: none)
};

class VelocitySolver {
 public:
  /// Configuration: `priority[i]`, `weight[i]` per row of A (constraint), joint weights W_q,
  /// velocity limits per joint (> 0, or +inf). Allocates all workspaces.
  VelocitySolver(const std::vector<int>& priority, const std::vector<double>& weight,
                 const Eigen::VectorXd& joint_weights, const Eigen::VectorXd& velocity_limits,
                 const SolverOptions& options);

  /// Solves for qdot (size n). A is m x n, b is m. No allocation, no exceptions.
  [[nodiscard]] SolveReport solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, Eigen::VectorXd& qdot);
  /// The same with only the rows i where active[i] != 0 (m entries; nullptr: every row): an
  /// inactive row takes no part in its level (no work, and the level's sigma_min and damping
  /// are those of its active rows), as if the problem were built without it.
  [[nodiscard]] SolveReport solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active,
                                  Eigen::VectorXd& qdot);

  /// The projector onto the null space of the levels above the last one (scaled coordinates
  /// x = W_q^1/2 qdot), as left by the last solve. For tests and diagnostics.
  const Eigen::MatrixXd& nullSpaceProjector() const { return N_; }

  int numLevels() const { return static_cast<int>(levels_.size()); }
  /// Priority value of level k.
  int levelPriority(int k) const { return levels_[static_cast<std::size_t>(k)].priority; }

 private:
  struct Level {
    int priority = 1;
    std::vector<int> rows;
    Eigen::VectorXd sqrt_weight;
    // The active rows are packed at the top: Ahat, Atil (m x n), bhat, r (m). G, U, work, ev:
    // the decomposition, d x d with d = min(m, n) (rows form, or the normal form when m > n).
    Eigen::MatrixXd Ahat, Atil, G, UtA, tmp;
    Eigen::VectorXd bhat, r, coef, Utr, ev;
    Eigen::MatrixXd U;  // eigenvectors of G (symmetricEigen: no allocation); the next solve's warm start
    Eigen::MatrixXd work;
    Eigen::MatrixXd C;  // Cholesky factor of G (fast path)
    int warm = 0;       // U holds the last solve's eigenvectors, of this size (0: none)
  };
  /// The well-conditioned fast path of one level with m active rows (G = A~ A~^T formed, r
  /// set): true if taken (x_, N_ and L.r updated), false if the level needs the eigen-decomposition.
  template <bool kFull>
  bool solveWellConditioned(Level& L, int m, double eps, double tol2, bool last);
  /// One level with m active rows packed at the top (kFull: every row of the level): the fast
  /// path where it applies, else solveByEigen; the report updated. Returns the level's rank.
  template <bool kFull>
  int solveLevel(Level& L, int m, int dof, bool first, bool last, SolveReport& rep);
  /// The level by the eigen-decomposition of A~ A~^T (m <= n) or of A~^T A~ (m > n), damped;
  /// x_, N_ (unless last), L.r and the report updated. Returns the level's rank.
  /// `formed`: G = A~ A~^T is already in L.G (m <= n).
  int solveByEigen(Level& L, int m, int dof, SolveReport& rep, bool last, bool formed);

  std::vector<Level> levels_;
  Eigen::VectorXd inv_sqrt_wq_, vmax_, x_, dx_, g_;
  Eigen::MatrixXd N_;
  SolverOptions opt_;
  int n_ = 0, rows_ = 0;
};

}  // namespace itasc
