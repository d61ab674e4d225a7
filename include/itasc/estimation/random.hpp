#pragma once
// Random numbers for the sampling estimators (particle filter, multi-hypothesis start):
// xoshiro256** (Blackman and Vigna 2018) seeded by splitmix64, uniforms on [0, 1) from the top
// 53 bits, standard normals by the Marsaglia polar method (the second of each pair kept).
// The same seed gives the same sequence on every platform (no std:: distribution, whose
// algorithms the standard leaves to the library). No allocation, no exceptions.

#include <cmath>
#include <cstdint>

namespace itasc {

class RandomStream {
 public:
  explicit RandomStream(std::uint64_t seed = 1) { seed_(seed); }
  void reseed(std::uint64_t seed) { seed_(seed); }

  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  /// Uniform on [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Standard normal.
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  void seed_(std::uint64_t seed) {
    std::uint64_t z = seed;
    for (auto& s : s_) {  // splitmix64
      z += 0x9e3779b97f4a7c15ULL;
      std::uint64_t x = z;
      x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
      x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
      s = x ^ (x >> 31);
    }
    has_spare_ = false;
  }
  std::uint64_t s_[4];
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace itasc
