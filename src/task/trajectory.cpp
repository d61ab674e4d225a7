#include "itasc/task/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace itasc {

Trajectory Trajectory::constant(double v) {
  Trajectory t;
  t.kind = Kind::Constant;
  t.value = v;
  return t;
}

Trajectory Trajectory::ramp(double from, double to, double t_start, double t_end) {
  if (!(t_end > t_start)) throw std::invalid_argument("ramp: t_end must be after t_start");
  Trajectory t;
  t.kind = Kind::Ramp;
  t.value = from;
  t.value2 = to;
  t.t_start = t_start;
  t.t_end = t_end;
  return t;
}

Trajectory Trajectory::sine(double amplitude, double period, double phase, double offset) {
  if (!(period > 0)) throw std::invalid_argument("sine: period must be positive");
  Trajectory t;
  t.kind = Kind::Sine;
  t.amplitude = amplitude;
  t.period = period;
  t.phase = phase;
  t.offset = offset;
  return t;
}

Trajectory Trajectory::table(std::vector<double> times, std::vector<double> values) {
  if (times.size() != values.size() || times.empty())
    throw std::invalid_argument("table: times and values must be non-empty and of equal length");
  for (std::size_t i = 1; i < times.size(); ++i)
    if (!(times[i] > times[i - 1])) throw std::invalid_argument("table: times must increase strictly");
  Trajectory t;
  t.kind = Kind::Table;
  t.times = std::move(times);
  t.values = std::move(values);
  return t;
}

void Trajectory::evaluate(double t, double& y, double& ydot) const {
  switch (kind) {
    case Kind::Constant:
      y = value;
      ydot = 0;
      return;
    case Kind::Ramp:
      if (t <= t_start) {
        y = value;
        ydot = 0;
      } else if (t >= t_end) {
        y = value2;
        ydot = 0;
      } else {
        ydot = (value2 - value) / (t_end - t_start);
        y = value + ydot * (t - t_start);
      }
      return;
    case Kind::Sine: {
      const double w = 2.0 * M_PI / period;
      double sn = 0, cs = 0;
#ifdef __GLIBC__
      ::sincos(w * t + phase, &sn, &cs);  // one argument reduction for both (the same values)
#else
      sn = std::sin(w * t + phase);
      cs = std::cos(w * t + phase);
#endif
      y = offset + amplitude * sn;
      ydot = amplitude * w * cs;
      return;
    }
    case Kind::Table: {
      if (t <= times.front()) {
        y = values.front();
        ydot = 0;
        return;
      }
      if (t >= times.back()) {
        y = values.back();
        ydot = 0;
        return;
      }
      const auto it = std::upper_bound(times.begin(), times.end(), t);
      const std::size_t i = static_cast<std::size_t>(it - times.begin());
      ydot = (values[i] - values[i - 1]) / (times[i] - times[i - 1]);
      y = values[i - 1] + ydot * (t - times[i - 1]);
      return;
    }
  }
}

std::string Trajectory::describe() const {
  char buf[200];
  switch (kind) {
    case Kind::Constant:
      std::snprintf(buf, sizeof buf, "constant %.6g", value);
      break;
    case Kind::Ramp:
      std::snprintf(buf, sizeof buf, "ramp %.6g -> %.6g over [%.6g, %.6g] s", value, value2, t_start, t_end);
      break;
    case Kind::Sine:
      std::snprintf(buf, sizeof buf, "sine %.6g + %.6g sin(2 pi t / %.6g + %.6g)", offset, amplitude, period, phase);
      break;
    case Kind::Table:
      std::snprintf(buf, sizeof buf, "table of %zu points over [%.6g, %.6g] s", times.size(), times.front(),
                    times.back());
      break;
  }
  return buf;
}

}  // namespace itasc
