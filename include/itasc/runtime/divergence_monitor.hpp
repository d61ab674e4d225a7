#pragma once
// Divergence of the estimate, detected from the innovations (docs/estimation.md "Recovery of
// the estimate"; EstimatorOptions::divergence_window):
//  * NIS: the sum of the normalised innovations squared of the readings used over the last W
//    cycles exceeds the 1 - p quantile of chi^2 with as many degrees of freedom k as readings
//    (Wilson-Hilferty: k (1 - 2/(9k) + z_p sqrt(2/(9k)))^3, z_p the normal quantile; within
//    0.5% of the exact quantile for k >= 20), tested once the window holds at least 20 readings;
//  * a gate lock-out: the filter had to inflate P to accept a reading (lockout_recoveries);
//  * gating (an estimator without a gate lock-out of its own, Estimator::locksOutGating: the
//    smoother): more than a tenth of the window's readings (and at least 20) were gated. A
//    consistent filter gates about 6e-5 of its readings at the default gate of 16 (4 sigma); an
//    estimate locked onto a wrong mode gates the readings that would tell it so (all of one
//    laser's, for a wrong plane beside a right barrel: half of them), while the NIS of those it
//    still uses looks consistent (and the smoother has no lock-out to end that);
//  * readings that arrive (finite, in range) while their feature's model loop has no physical
//    solution at the estimate, in every cycle of the window.
// After a detection the monitor waits a whole window before it tests again. W cycles of ring
// buffer are allocated at configuration; update() is allocation-free.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace itasc {

enum class DivergenceCause : std::uint8_t { None, Innovations, GateLockout, LoopsAtEstimate, Gating };
inline const char* toString(DivergenceCause c) {
  switch (c) {
    case DivergenceCause::None: return "none";
    case DivergenceCause::Innovations: return "innovations";
    case DivergenceCause::GateLockout: return "gate_lockout";
    case DivergenceCause::LoopsAtEstimate: return "loops_at_estimate";
    case DivergenceCause::Gating: return "gating";
  }
  return "?";
}

class DivergenceMonitor {
 public:
  /// window: cycles (0: off); probability p of a false alarm per test of a consistent filter.
  DivergenceMonitor(int window, double probability) : window_(window) {
    // z_p, the standard normal's 1 - p quantile: the tail's asymptotic expansion, refined by
    // Newton steps on Q(z) = erfc(z / sqrt 2) / 2 = p.
    const double L = -2 * std::log(probability);
    double z = std::sqrt(std::max(1.0, L - std::log(L) - std::log(2 * M_PI)));
    for (int i = 0; i < 4; ++i) {
      const double q = 0.5 * std::erfc(z / std::sqrt(2.0)), pdf = std::exp(-0.5 * z * z) / std::sqrt(2 * M_PI);
      z += (q - probability) / pdf;
    }
    z_ = z;
    if (window_ > 0) {
      nis_.assign(static_cast<std::size_t>(window_), 0.0);
      used_.assign(static_cast<std::size_t>(window_), 0);
      gated_.assign(static_cast<std::size_t>(window_), 0);
    }
  }
  bool enabled() const { return window_ > 0; }

  /// One cycle: the NIS sum and number of the readings used, the readings gated, lock-out
  /// recoveries, and whether some reading arrived while its model loop failed. Returns the
  /// cause of a detection.
  DivergenceCause update(double nis, int used, int gated, int lockouts, bool readings_without_loop) {
    if (window_ <= 0) return DivergenceCause::None;
    const std::size_t k = static_cast<std::size_t>(head_);
    sum_ += nis - nis_[k];
    count_ += used - used_[k];
    gated_count_ += gated - gated_[k];
    nis_[k] = nis;
    used_[k] = used;
    gated_[k] = gated;
    head_ = (head_ + 1) % window_;
    no_loop_run_ = readings_without_loop ? no_loop_run_ + 1 : 0;
    if (holdoff_ > 0) {
      --holdoff_;
      return DivergenceCause::None;
    }
    DivergenceCause c = DivergenceCause::None;
    if (lockouts > 0) c = DivergenceCause::GateLockout;
    else if (no_loop_run_ >= window_) c = DivergenceCause::LoopsAtEstimate;
    else if (count_ >= 20 && sum_ > quantile(count_)) c = DivergenceCause::Innovations;
    else if (gated_count_ >= 20 && 10 * gated_count_ > count_ + gated_count_) c = DivergenceCause::Gating;
    if (c != DivergenceCause::None) restart();
    return c;
  }
  /// The chi^2(k) quantile the NIS sum is tested against.
  double quantile(int k) const {
    const double a = 2.0 / (9.0 * k), b = 1.0 - a + z_ * std::sqrt(a);
    return k * b * b * b;
  }
  /// Forget the window (after a restart of the estimate) and wait a whole window.
  void restart() {
    for (auto& v : nis_) v = 0.0;
    for (auto& v : used_) v = 0;
    for (auto& v : gated_) v = 0;
    sum_ = 0.0;
    count_ = 0;
    gated_count_ = 0;
    no_loop_run_ = 0;
    holdoff_ = window_;
  }

 private:
  int window_ = 0, head_ = 0, count_ = 0, gated_count_ = 0, no_loop_run_ = 0, holdoff_ = 0;
  double sum_ = 0.0, z_ = 0.0;
  std::vector<double> nis_;
  std::vector<int> used_, gated_;
};

}  // namespace itasc
