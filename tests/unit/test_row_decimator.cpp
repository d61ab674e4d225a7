// The row decimation of log.csv (--log-rate) and of the view data (io/row_decimator.hpp).
#include <gtest/gtest.h>

#include <map>

#include "itasc/io/row_decimator.hpp"

namespace itasc {
namespace {

TEST(RowDecimator, KeepsEveryRowWithoutARate) {
  RowDecimator d;
  for (int k = 0; k < 10; ++k) EXPECT_TRUE(d.keep(k * 1e-3));
}

TEST(RowDecimator, KeepsTheFirstCycleOfEveryPeriodAndAtMostRatePerSecond) {
  for (const double rate : {60.0, 50.0, 7.0, 1000.0}) {
    RowDecimator d(rate);
    std::map<long, int> per_second;
    int kept = 0;
    double last = -1;
    for (long k = 0; k <= 16000; ++k) {
      const double t = static_cast<double>(k) * 1e-3;
      if (!d.keep(t)) continue;
      ++kept;
      ++per_second[static_cast<long>(std::floor(t + 1e-9))];
      if (last >= 0) {
        EXPECT_LE(t - last, 1.0 / rate + 1e-3 + 1e-12) << "rate " << rate << ", t " << t;
      }
      last = t;
    }
    for (const auto& [s, n] : per_second) EXPECT_LE(n, static_cast<int>(rate)) << "rate " << rate << ", second " << s;
    EXPECT_EQ(kept, static_cast<int>(std::floor(16.0 * rate + 1e-9)) + 1) << "rate " << rate;
  }
}

TEST(RowDecimator, FiftyHertzAtOneMillisecondKeepsEveryTwentiethCycle) {
  RowDecimator d(50);
  for (long k = 0; k <= 200; ++k) EXPECT_EQ(d.keep(static_cast<double>(k) * 1e-3), k % 20 == 0) << k;
}

}  // namespace
}  // namespace itasc
