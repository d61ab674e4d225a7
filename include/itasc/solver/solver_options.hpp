#pragma once
// Options of the velocity solver (velocity_solver.hpp), in the solver's own layer: the task
// model holds one, the solver needs nothing else of the task.

namespace itasc {

struct SolverOptions {
  /// Damping phases in as the smallest singular value sigma_min of the weighted A of a level
  /// falls below `damping_threshold`: lambda^2 = max_damping^2 (1 - (sigma_min / threshold)^2).
  double damping_threshold = 0.02;
  double max_damping = 0.05;
  /// Singular values below this are treated as zero when forming null-space projectors.
  double rank_tolerance = 1e-9;
  /// A level is "not achieved" when its weighted residual exceeds this (unit of b: m/s, rad/s).
  double residual_tolerance = 1e-6;
  /// Joint-velocity limits: from the robot model, scaled by this factor (0 < f <= 1).
  double velocity_limit_factor = 1.0;
  /// Solve a level by Cholesky where its sigma_min is shown to exceed damping_threshold (one
  /// factorisation of A~ A~^T - threshold^2 I decides it), instead of the eigen-decomposition:
  /// the same qdot to rounding, fewer operations. Off: always the eigen-decomposition (exact
  /// sigma_min in SolveReport).
  bool cholesky_fast_path = true;
  /// The bounded solve: where SNS scales a level, leaves a bound violated or keeps a level
  /// from its optimum by a saturation of a level above, solve the level again by the active
  /// set (velocity_solver_active_set.cpp) and keep that where it does better. Off: SNS alone
  /// (cheaper where bounds bind; docs/design.md 11e has what it costs and gains).
  bool active_set = true;
  /// With active_set: where SNS scaled a level at its rank stop, no level above saturated, a
  /// dual bound (LP duality, velocity_solver_active_set.cpp) may show that no point under the
  /// bounds serves the level in full; then the active set, whose result would not be kept, and
  /// the LP certificate are not run (SolveReport::active_set_excluded). A solve gives the same
  /// qdot and report bit for bit as with this off from the same solver state; over consecutive
  /// solves the same to rounding (a skipped active set leaves the eigen path's warm start as it
  /// was), and the box path no longer hands the general path a problem where the skipped
  /// certificate would have been undecided (tests/unit/test_solver_dual_bound.cpp). Off: always
  /// tried, to test that and to measure what it saves (bench/bench_bounds.cpp).
  bool dual_bound = true;
  /// The bounded solve where no inequality row counts (joint bounds only): the same SNS passes
  /// and active-set iterations in reduced coordinates, a saturated joint a removed column of the
  /// levels' stacked rows (velocity_solver_box.cpp), instead of n x n null-space projectors: the
  /// same qdot and report to rounding (docs/design.md 11f). The general path solves the problems
  /// where a rank decision lies near rounding, all of them where cholesky_fast_path is off (exact
  /// sigma_min asked for), and all of them where this is off.
  bool box_path = true;
};

}  // namespace itasc
