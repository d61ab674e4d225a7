#pragma once
// Desired trajectories y_d(t) of a scalar constraint, with their exact time derivative.
// Units are those of the constrained output (m, rad); t in s.

#include <string>
#include <vector>

namespace itasc {

struct Trajectory {
  enum class Kind { Constant, Ramp, Sine, Table };
  Kind kind = Kind::Constant;
  // Constant: value. Ramp: from `value` at t_start to `value2` at t_end, constant outside.
  // Sine: offset + amplitude sin(2 pi t / period + phase), one axis of a Lissajous curve.
  // Table: piecewise-linear through (times[i], values[i]), constant beyond the ends.
  double value = 0, value2 = 0, t_start = 0, t_end = 1;
  double amplitude = 0, period = 1, phase = 0, offset = 0;
  std::vector<double> times, values;

  static Trajectory constant(double v);
  static Trajectory ramp(double from, double to, double t_start, double t_end);
  static Trajectory sine(double amplitude, double period, double phase, double offset);
  static Trajectory table(std::vector<double> times, std::vector<double> values);

  /// y_d(t) and dy_d/dt(t). No allocation; bounded work (binary search for tables).
  void evaluate(double t, double& y, double& ydot) const;
  std::string describe() const;
};

/// A trajectory given by the caller instead of the task file's (an online reference): a
/// non-owning reference to a function that writes y_d(t) and dy_d/dt(t) of one constraint, in
/// the constraint's unit (m, rad) and that unit per second, at t in s. Controller::setTrajectory
/// installs it; the rows evaluate it once per cycle (once per distinct t).
///
/// Real time: calling it is one indirect call, and nothing is copied or allocated. The function
/// itself must not allocate, block or throw for Controller::step to keep those guarantees; that
/// is the caller's part. It returns false, or writes a non-finite value, when it has no reference
/// at t: the constraint then keeps its last good target with ydot_d = 0 (before any good one:
/// the task file's trajectory), and the cycle reports it (CycleStatus::bad_references).
/// The referenced function and its context must outlive their use (until cleared or the
/// Controller is gone).
class TrajectoryCallback {
 public:
  using Function = bool (*)(void* context, double t, double& yd, double& yd_dot);
  TrajectoryCallback() = default;  ///< empty: the task file's trajectory
  TrajectoryCallback(Function f, void* context) : f_(f), context_(context) {}
  /// A reference to a callable `bool f(double t, double& yd, double& yd_dot)` kept by the caller.
  template <class F>
  static TrajectoryCallback of(F& f) {
    return {[](void* c, double t, double& yd, double& yd_dot) { return static_cast<bool>((*static_cast<F*>(c))(t, yd, yd_dot)); },
            static_cast<void*>(&f)};
  }
  explicit operator bool() const { return f_ != nullptr; }
  bool operator()(double t, double& yd, double& yd_dot) const { return f_(context_, t, yd, yd_dot); }

 private:
  Function f_ = nullptr;
  void* context_ = nullptr;
};

}  // namespace itasc
