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
// Joint-velocity limits (the unbounded solve): if any |qdot_i| exceeds its limit, all of qdot
// is scaled by one factor s < 1 (the direction is kept).
//
// Bounds (the bounded solve, velocity_solver_bounds.cpp): hard limits lower <= qdot <= upper
// per joint (with the velocity limits folded in), above every level, by Saturation in the Null
// Space (Flacco, De Luca & Khatib, "Control of redundant robots under hard joint constraints:
// saturation in the null space", IEEE T-RO 31(3), 2015, Algorithm 1), in the scaled
// coordinates x = W_q^1/2 qdot. Per level k, from the result x_{k-1} of the levels above and
// their null-space projector N_{k-1}:
//   * saturated joints W (empty at first) are set to their bound c_W by a motion in the null
//     space of the levels above, x~ = x_{k-1} + N_{k-1}(:,W) N_{k-1}(W,W)^+ (c_W - x_{k-1,W}),
//     and removed from the level's freedom, Nbar = N_{k-1} - N_{k-1}(:,W) N_{k-1}(W,W)^+ N_{k-1}(W,:)
//     (the projector onto null(levels above) with x_W = 0);
//   * the level is solved as above with N = Nbar, on the scaled target s b^_k: x(s) = a + s beta;
//   * if x(1) leaves the bounds, the task scale s* = the largest s in [0, 1] with x(s) inside
//     the bounds is recorded, the most critical joint (the one that limits s*) joins W at the
//     bound it crosses, and the level is solved again; this stops when x(1) fits (s = 1), or
//     when a further saturation would cost the level rank, where the best (W, s*) found is taken.
//     Where no s fits (below the first level, a zero target undoes what the levels above did,
//     and that can leave the bounds), the level stands still: x_k = x_{k-1}, reported at scale 0.
// The box must hold qdot = 0 (lower <= 0 <= upper: standing still is allowed, as SNS assumes;
// the Controller's bounds always do); the result then lies in the box. Otherwise, or where a
// saturation is not reachable in the null space, qdot is clipped into the box afterwards and
// SolveReport::clipped says so.
// A level's saturated joints stay at their bounds for the levels below (their null space is
// Nbar minus the level's row space). Priorities are kept: a lower level moves in the null
// space of the higher ones, and a level that cannot be served within the bounds is scaled
// (SolveReport::scale, scaled_level), not traded against the levels below. Where no bound is
// reached, the result is that of the unbounded solve, bit for bit. At most n + 1 passes per
// level, each one saturation and one level solve; nothing allocates. The level's solve is
// linear in its target, x(s) = x~ + A~^#(lambda) (s b^ - A^ x~) with lambda set by A~ alone, so
// x(0) = x(1) - beta with beta = A~^#(lambda) b^ from the same factorisation (no second solve),
// and the level's result at the best s is a + s beta with the projector that pass left (no
// final solve). (A sequential rank-1 update of x~ and Nbar per new bound, cheaper than the
// batch formula above, was tried and dropped: where W's rows are nearly dependent in the null
// space, it steps by 1/(c_b Nbar c_b^T) along a direction the batch pseudoinverse cuts off, and
// the bounded incidence example of docs/design.md 11d then lost its priority-1 paths.)
//
// Inequality rows (output bounds; the constructor's `inequality` mask, the bounded solve's
// row_lower, row_upper): row i asks row_lower_i <= A_i qdot <= row_upper_i instead of
// A_i qdot = b_i (the Controller's rows are the velocity damper of an output's bounds,
// TaskRows::rowLower). They join SNS as general bounds (Flacco & De Luca's SNS with task-space
// constraints; docs/design.md 11d): at the level of their priority and at every level below,
// the set of bounds is the joint box plus the inequality rows c_g x in [l_g, u_g] of the levels
// so far; a violated one is saturated like a joint, at the bound it crosses, by a motion in the
// null space of the levels above (x~ = x_{k-1} + M^+ (c_W - C_W x_{k-1}), M = C_W N_{k-1},
// Nbar = N_{k-1} - M^+ M; a joint's row is e_j^T), the critical one first, the level's
// equality rows scaled where the bounds cannot let them be served. An inequality so ranks
// above the equalities of its own level, binds every lower level (an active one stays at its
// bound through Nbar, an inactive one is checked as a bound), and never changes a higher
// level's rows. A row violated at s = 0 that no s in [0, 1] fixes is the most critical; where
// the state before the level violates a row, the rank stop waits until some s fits; where the
// level still leaves a row violated, it is tried again with those rows saturated first (at
// most 3 tries, each from the level's own target). A level with inequality rows only is
// saturation alone. The unbounded solve ignores inequality rows. SolveReport::
// inequalities_active counts those held at a bound.
//
// The active set (velocity_solver_active_set.cpp; SolverOptions::active_set, on by default):
// SNS never releases a saturation, so where it scales a level, leaves a bound violated, or a
// saturation of a level above keeps a level from its optimum, the level is solved again as
// the lexicographic optimum's least squares under its bounds, by a primal active-set method
// over the same saturate-and-solve steps (a blocking bound joins the working set, one whose
// multiplier has the wrong sign leaves it), in the null space of the levels' rows alone where a
// level above saturated (their images kept, their saturations released where that helps).
// Its result is kept where it serves the level in full, holds a bound SNS did not, or leaves a
// smaller residual where SNS did not scale the level; a task scale in (0, 1) that no point
// beats stands (SNS keeps the level's direction). An LP certificate at SNS's rank stop shows
// where its scale is the largest, and the active set is not tried there; before it, where no
// level above saturated, a dual bound on the level's residual over the bounds (LP duality,
// SolverOptions::dual_bound) may show that no point serves the level in full: then neither
// runs, as the active set's result would not be kept. docs/design.md 11e has the measured gap
// to the optimum with and without the active set.
//
// The box path (velocity_solver_box.cpp; SolverOptions::box_path, on by default): where no
// inequality row counts, the same algorithm in reduced coordinates, a saturated joint a
// removed column: each pass and iterate one Cholesky factor of the levels' stacked rows on the
// free joints instead of n x n projector updates. The same qdot and report as the general path
// to rounding (tests/unit/test_solver_box.cpp); it declines, and the general path solves the
// problem, where a rank decision lies near rounding (docs/design.md 11f). After a box-path
// solve, nullSpaceProjector() is not the bounded solve's projector.

#include <algorithm>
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
  bool scaled = false;          ///< joint-velocity limit scaling (bounded solve: a task scaled below 1)
  double scale = 1.0;           ///< the common factor applied to qdot (bounded solve: smallest task scale)
  int scaled_level = 0;         ///< bounded solve: priority of the first level scaled below 1 (0: none)
  int saturated = 0;            ///< bounded solve: joints held at a bound
  int inequalities_active = 0;  ///< bounded solve: inequality rows held at a bound
  /// bounded solve: levels whose result is the active set's, not SNS's (SNS scaled the level
  /// where it could be served in full, left a bound violated, or could do better without a
  /// saturation of a level above)
  int active_set_levels = 0;
  /// bounded solve: levels SNS scaled where a dual bound showed that no point serves them in
  /// full, so the active set was not tried (SolverOptions::dual_bound)
  int active_set_excluded = 0;
  /// bounded solve: solved by the box path (SolverOptions::box_path), not the general one
  bool box_path = false;
  /// bounded solve: some bound could not be met by saturation (rank-deficient null space) and
  /// qdot was clipped into the bounds after the solve: priorities may be broken in this cycle.
  bool clipped = false;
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
                 const SolverOptions& options, const std::vector<std::uint8_t>& inequality = {});

  /// Solves for qdot (size n). A is m x n, b is m. No allocation, no exceptions.
  [[nodiscard]] SolveReport solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, Eigen::VectorXd& qdot);
  /// The same with only the rows i where active[i] != 0 (m entries; nullptr: every row): an
  /// inactive row takes no part in its level (no work, and the level's sigma_min and damping
  /// are those of its active rows), as if the problem were built without it.
  [[nodiscard]] SolveReport solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active,
                                  Eigen::VectorXd& qdot);
  /// The bounded solve (see the header comment): lower[i] <= qdot[i] <= upper[i] (rad/s or m/s;
  /// +-inf for none), intersected with +-velocity limit; the bounds must overlap (lower <= upper
  /// after that), else Failed with qdot zero. `active` as above (nullptr: every row).
  [[nodiscard]] SolveReport solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active,
                                  const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, Eigen::VectorXd& qdot);
  /// The bounded solve with inequality rows: row_lower[i] <= A_i qdot <= row_upper[i] for the
  /// rows the constructor's `inequality` marks (m entries each, read for those rows only; +-inf
  /// for a side without a bound; NaN or lower > upper: Failed). b is not read for them.
  [[nodiscard]] SolveReport solve(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active,
                                  const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                                  const Eigen::VectorXd& row_lower, const Eigen::VectorXd& row_upper,
                                  Eigen::VectorXd& qdot);
  /// Number of inequality rows.
  int numInequalities() const { return static_cast<int>(ineq_row_.size()); }

  /// Sets the constraint weight of row `row` (> 0, finite) for the solves that follow: the same
  /// as a solver built with it. Between solves; no allocation; false (and nothing changed) for
  /// a bad row or value.
  bool setWeight(int row, double weight);

  /// The projector onto the null space of the levels above the last one (scaled coordinates
  /// x = W_q^1/2 qdot), as left by the last solve (after a bounded solve by the box path: that
  /// of the levels solved before the first that reached a bound, not the bounded solve's). For
  /// tests and diagnostics.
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
    Eigen::VectorXd bhat, r, coef, coef_b, Utr, ev;
    Eigen::VectorXd bhat0;  // the level's full target b^ (the bounded solve scales bhat in place)
    Eigen::MatrixXd U;  // eigenvectors of G (symmetricEigen: no allocation); the next solve's warm start
    Eigen::MatrixXd work;
    Eigen::MatrixXd C;  // Cholesky factor of G (fast path)
    int warm = 0;       // U holds the last solve's eigenvectors, of this size (0: none)
    int packed = 0;     // the bounded solve: active rows packed in this solve
    // The eigen path's damping and rank decisions of the last solve (for levelBeta).
    double eig_lambda2 = 0.0, eig_zero2 = 0.0;
    int eig_meaningful = 0;
  };
  /// Sizes a level's workspaces for m rows and n joints.
  static void sizeLevel(Level& L, int m, int n);
  /// The active set's start where neither SNS's result nor the state before the level holds
  /// every bound (velocity_solver_active_set.cpp): the inequality rows the state before the
  /// level violates are driven to their bounds as a level of their own (phase 1), the other
  /// bounds held; true if that reaches a point that holds them all (then qp_x_).
  bool findFeasiblePoint(int dof);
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
  /// Packs the level's active rows of (A, b) at the top of its workspaces; returns their number.
  int packLevel(Level& L, const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active);
  /// beta = A~^#(lambda) b^ of the level just solved with want_beta_ set (the fast path
  /// leaves it to be computed here, from its factor, only where a bound is crossed).
  const Eigen::VectorXd& levelBeta(Level& L, int m);
  /// solveLevel<kFull> for m active rows of L.
  int runLevel(Level& L, int m, int dof, bool first, bool last, SolveReport& rep);
  /// The bounded solve's level (SNS); returns the freedom it takes: its rank plus the rank of
  /// its saturations.
  int solveLevelBounded(Level& L, int m, int dof, bool first, bool last, SolveReport& rep);
  /// One SNS pass over the level from x_, N_, with the seeds saturated first.
  int attemptLevel(Level& L, int m, int dof, bool first, bool last, SolveReport& rep);
  /// The level as least squares under its bounds by a primal active-set method
  /// (velocity_solver_active_set.cpp), from the feasible point qp_x_ with the working set fix_
  /// (first nfix_, each at its bound there): true at an optimum (x_, N_, fix_ and `out` as
  /// its level solve left them, `taken` the freedom it takes), false if the iteration bound
  /// was reached.
  bool activeSetLevel(Level& L, int m, int dof, bool first, bool last, SolveReport& out, int& taken);
  /// The working-set entry whose multiplier has the wrong sign (the most wrong), or -1: the
  /// KKT conditions of the level solved with the working set fix_ at x_ (L.r its residual).
  int wrongSignMultiplier(const Level& L, int m);
  /// Where SNS scaled a level or left a bound violated: the active-set level in its place if it
  /// serves the level in full or holds what SNS did not (velocity_solver_active_set.cpp).
  bool tryActiveSet(Level& L, int m, int dof, bool first, bool last, SolveReport& rep, int& taken);
  /// After SNS: whether the active set should try the level (SNS's residual into stand_res_).
  bool needsActiveSet(Level& L, int m);
  /// The level's residual at x_ at its full target.
  double snsResidual(Level& L, int m);
  /// At SNS's rank stop (the pass that saturated the critical bound of the best pass, its
  /// level one rank short): true if the best pass's scale is the largest any point under the
  /// bounds allows (an LP certificate, velocity_solver_active_set.cpp), so the level cannot be
  /// served in full and the active set need not try.
  bool scaleIsMaximal(const Level& L, int m);
  /// At SNS's rank stop, the level scaled (the best pass at s in (0, 1); its point a + s beta
  /// formed in x1_): true if a dual bound (bounded::residualLowerBound, nu = the level's
  /// residual there) shows that no point the active set may reach serves the level in full
  /// (within its residual without bounds + 2 x the active set's tolerance). Then the active set,
  /// whose result would not be kept, and the certificate, which would only skip it, need not
  /// run. Only where no level above saturated and no seeds (the active set's null space is
  /// SNS's: N_prev_, or by the box path's factor, `box`); false where undecided.
  bool fullServiceExcluded(Level& L, int m, double s, bool box);
  /// N_prev_ = the projector onto the null space of the rows of the levels above the current
  /// one (level_index_), their saturations left out (the active set may release them; the
  /// levels' images stay); returns its rank.
  int rowsOnlyProjector();
  /// The working set fix_, c_ = every counted bound active at x (to rounding).
  void activeBoundsAt(const Eigen::VectorXd& x);
  /// True if x holds every counted bound (joints and inequality rows, saturated or not).
  bool allBoundsHeld(const Eigen::VectorXd& x) const;
  /// The counted inequality rows x violates, not seeds yet, join the seeds; returns how many.
  int addViolatedSeeds(const Eigen::VectorXd& x);
  /// x_ = x~, N_ = Nbar for the saturated set fix_/c_ (first nfix_) from x_prev_, N_prev_;
  /// returns the rank of N_prev_(W, W).
  int saturate();
  /// G = Gw_ (w x w, C_W N C_W^T) decomposed for G^+ (Cholesky where it is well conditioned,
  /// else the eigen-decomposition; into Uw_, evw_, sat_chol_); returns its rank.
  int decomposeSaturation(int w);
  /// d <- G^+ d with the last decomposeSaturation.
  void applySaturationInverse(int w, Eigen::Ref<Eigen::VectorXd> d);
  /// True if x lies within [xlo_, xhi_] and the counted inequality rows not saturated (to rounding).
  bool withinBounds(const Eigen::VectorXd& x) const;
  /// Bound `id` of the bounded solve: joint id < n, else inequality id - n: its row's value at
  /// x, its interval, whether it counts in this level.
  template <typename Derived>
  double boundValue(int id, const Eigen::MatrixBase<Derived>& x) const {
    return id < n_ ? x[id] : C_.row(id - n_).dot(x);
  }
  double boundLower(int id) const { return id < n_ ? xlo_[id] : clo_[id - n_]; }
  double boundUpper(int id) const { return id < n_ ? xhi_[id] : chi_[id - n_]; }
  bool boundCounts(int id) const { return id < n_ || ion_[static_cast<std::size_t>(id - n_)] != 0; }
  bool saturated(int id) const;
  /// The saturated set fix_ (first nfix_) into rep.saturated and rep.inequalities_active.
  void countSaturated(SolveReport& rep) const;
  /// True if every saturated inequality row is at (or within) its bound at x_.
  bool saturatedInequalitiesHeld() const;
  /// The bounded solve, with row bounds or without (nullptr).
  SolveReport solveBounded(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active,
                           const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, const Eigen::VectorXd* row_lower,
                           const Eigen::VectorXd* row_upper, Eigen::VectorXd& qdot);

  /// The bounded solve's levels by the general path (SNS, then the active set), into x_ and rep.
  void solveGeneral(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active, SolveReport& rep);
  /// The box path (velocity_solver_box.cpp, SolverOptions::box_path): the bounded solve where
  /// no inequality row counts, in reduced coordinates. Per level the same SNS passes
  /// (boxSnsLevel) and active-set iterations (boxActiveSet) as the general path, each one
  /// solve of the levels' stacked rows on the free joints (boxFace). False where it declines
  /// (a damped or rank-deficient solve, a rank decision near rounding): the general path then
  /// solves the problem from the start. On success x_ and rep hold the result.
  bool solveBox(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const std::uint8_t* active, SolveReport& rep);
  bool boxSnsLevel(Level& L, int m, bool first, SolveReport& rep, const SolveReport* seed, int seed_rank);
  /// scaleIsMaximal at SNS's rank stop, by the box path's factors: 1 shown, 0 not, -1 undecided.
  int boxScaleIsMaximal(Level& L, int m);
  /// c = N g with N the projector onto the null space of the rows above (bx_S_'s first bx_p_
  /// rows) on every joint, by their Cholesky factor; false where a pivot is at rounding.
  bool boxRowsNullSpace(const Eigen::VectorXd& g, Eigen::VectorXd& c);
  bool boxActiveSet(Level& L, int m, SolveReport& rep, bool& kept);
  bool boxActiveSetLevel(Level& L, int m, SolveReport& out, bool& converged);
  /// One face: x_ = x_prev_ + the minimum-norm step that holds the rows of the levels above
  /// (rows [0, bx_p_) of bx_S_), sets the fixed joints (bx_fixed_) to bx_v_ and serves the
  /// level's m rows at `target` (least squares where the free joints cannot); beta_ its response
  /// to the target (want_beta), bx_r_ the level's residual. Returns the level's rank, or kBoxBail;
  /// where fewer than stop_rank directions are left, returns their number without solving.
  int boxFace(Level& L, int m, const Eigen::VectorXd& target, int stop_rank, bool want_beta, SolveReport& rep);
  /// boxFace with the stacked rows' count p + m = Q fixed at compile time (0: at run time).
  template <int Q>
  int boxFaceQ(Level& L, int m, const Eigen::VectorXd& target, int stop_rank, bool want_beta, SolveReport& rep);
  /// The level's solve in null(U_F) the general eigen path would make (damped, rank-truncated),
  /// on A~ = A^_F P (m x f); returns the level's rank (velocity_solver_box.cpp).
  int boxDampedSolve(const Eigen::Ref<const Eigen::MatrixXd>& At, int m, int f, int meaningful, bool normal,
                     const Eigen::VectorXd& target, bool want_beta, SolveReport& rep);
  /// boxDampedSolve with the size of its M, d, fixed at compile time (0: at run time).
  template <int D>
  int boxDampedSolveD(const Eigen::Ref<const Eigen::MatrixXd>& At, int m, int f, int meaningful, bool normal,
                     const Eigen::VectorXd& target, bool want_beta, SolveReport& rep);
  /// The fixed joints of a face: the working set fix_ at c_, and (with_hold) the joints the
  /// levels above hold, at x_prev_.
  void boxFix(bool with_hold);
  /// The Cholesky factor of U_F U_F^T (U: the rows above, F: the joints not fixed) into bx_LU_;
  /// false where a pivot is within rounding of zero (U_F is near rank deficient).
  bool boxUpperFactor();
  bool boxActiveBoundsAt(const Eigen::VectorXd& x);
  /// The working-set entry to release (wrongSignMultiplier), -1 for none, -2 declined.
  int boxWrongSignMultiplier(int m);
  static constexpr int kBoxBail = -1000;
  Eigen::MatrixXd bx_S_, bx_SF_, bx_G_, bx_LU_, bx_LA_, bx_P_, bx_At_, bx_V_, bx_E_, bx_M_, bx_K_;
  Eigen::VectorXd bx_v_, bx_y_, bx_yb_, bx_r_, bx_ev_, bx_t_, bx_u_, bx_u0_, bx_d_, bx_w_, bx_w2_, bx_seed_x_;
  std::vector<int> bx_free_;
  std::vector<std::uint8_t> bx_fixed_, bx_hold_;
  int bx_p_ = 0;  // rows of the levels above the current one in bx_S_

  std::vector<Level> levels_;
  std::vector<std::pair<int, int>> row_place_;  // row -> (level, index within it)
  Eigen::VectorXd inv_sqrt_wq_, vmax_, x_, dx_, g_;
  Eigen::MatrixXd N_;
  // The bounded solve: bounds in x, the state before the level, x(1), the saturated set W of
  // the level (joints fix_, bound values c_) and the best pass found (its a, beta and the
  // projector its level left), the small decomposition of N(W, W); beta_ = A~^#(lambda) b^,
  // the level's response to its target, computed by the level solve when want_beta_ is set.
  Eigen::VectorXd sqrt_wq_, xlo_, xhi_, x_prev_, x1_, c_, dw_, evw_, tw_, beta_, best_a_, best_beta_;
  Eigen::MatrixXd N_prev_, NW_, Gw_, Uw_, best_N_;
  std::vector<int> fix_;
  bool want_beta_ = false;
  int beta_pending_ = 0;  // beta of the level just solved still to compute: 1 fast path, 2 eigen path
  // Inequality rows, ordered by level: g -> row of A; per level k, the inequalities of the
  // levels up to k are g < ineq_end_[k]; their rows C = A_i W_q^-1/2 and bounds of this solve,
  // whether each counts (active, some finite bound), and np_ = the prefix of the current level.
  std::vector<int> ineq_row_, ineq_end_;
  std::vector<std::uint8_t> ion_;
  Eigen::MatrixXd C_;
  Eigen::VectorXd clo_, chi_, seed_c_;
  std::vector<int> seed_;  // inequality bounds saturated first in a level (ids n + g), nseed_ of them
  int np_ = 0, nseed_ = 0;
  int nfix_ = 0;
  /// Bound `id` joins the working set fix_/c_ at value c (an SNS saturation, an active bound).
  void fixBound(int id, double c) {
    fix_[static_cast<std::size_t>(nfix_)] = id;
    c_[nfix_] = c;
    ++nfix_;
  }
  // The active-set level (velocity_solver_active_set.cpp): its point, the multipliers, SNS's
  // result kept to fall back to; the level's residual without bounds (attempt 1, pass 0), the
  // scale SNS ended with and whether it held every bound.
  Eigen::VectorXd qp_x_, mu_, sns_x_, sns_c_;
  Eigen::MatrixXd sns_N_;
  std::vector<int> sns_fix_;
  int sns_nfix_ = 0;
  /// SNS's result (x_ and its working set) kept for the active set to fall back to, and restored.
  void keepSnsResult() {
    sns_x_ = x_;
    sns_nfix_ = nfix_;
    std::copy(fix_.begin(), fix_.begin() + nfix_, sns_fix_.begin());
    sns_c_.head(nfix_) = c_.head(nfix_);
  }
  void restoreSnsResult() {
    x_ = sns_x_;
    nfix_ = sns_nfix_;
    std::copy(sns_fix_.begin(), sns_fix_.begin() + nfix_, fix_.begin());
    c_.head(nfix_) = sns_c_.head(nfix_);
  }
  double free_res2_ = -1.0, level_scale_ = 1.0, stand_res_ = 0.0;
  bool level_held_ = true, scale_maximal_ = false, level_fit_ = false;  // level_fit_: SNS served it at s = 1
  bool full_excluded_ = false;  // fullServiceExcluded at SNS's rank stop: the level cannot be served in full
  /// SNS scaled the level, held its bounds, and the dual bound excluded full service: the
  /// active set need not try (needsActiveSet).
  bool activeSetExcluded() const { return full_excluded_ && level_held_ && level_scale_ > 0.0 && level_scale_ < 1.0; }
  bool sat_chol_ = false;   // decomposeSaturation: the Cholesky factor (else eigenvectors) in Uw_
  double sat_zero_ = 0.0;   // its eigen path's zero threshold
  bool higher_saturated_ = false;  // a level above the current one saturated a bound
  int level_index_ = 0;
  Eigen::MatrixXd PA_, PG_, PU_;  // rowsOnlyProjector's workspaces (max level rows x n, x max rows)
  Eigen::VectorXd Pev_;
  Level phase1_;                  // findFeasiblePoint's level: the violated inequality rows
  std::vector<int> phase1_row_;   // its rows' inequality ids g
  bool n_modified_ = false;  // N_ differs from I after a one-level bounded solve (a saturation)
  SolverOptions opt_;
  int n_ = 0, rows_ = 0;
};

}  // namespace itasc
