// SPDX-License-Identifier: GPL-3.0-or-later
// The integrator's own sincos of the half step's advance against libm's.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "rlgc/daq/virtual/angle_series.hpp"

using rlgc::sim::kSincosSeriesReach_rad;
using rlgc::sim::sincos_of_advance;

TEST(AngleSeries, SincosOfAdvanceIsWithinRoundingOfLibmOverItsReach) {
  // A dense grid over the series' whole reach, its ends included: the truncation is below
  // 2e-17 there, so what is left is rounding (without the sine's last term, y¹⁹/19!, it errs
  // by 4.4e-16 at the ends and fails this).
  constexpr int kPoints = 2'000'001;
  double worst_sin = 0.0;
  double worst_cos = 0.0;
  for (int i = 0; i < kPoints; ++i) {
    const double y = kSincosSeriesReach_rad * (2.0 * i / (kPoints - 1) - 1.0);
    double s = 0.0;
    double c = 0.0;
    sincos_of_advance(y, s, c);
    worst_sin = std::max(worst_sin, std::abs(s - std::sin(y)));
    worst_cos = std::max(worst_cos, std::abs(c - std::cos(y)));
  }
  constexpr double kUlpOfOne = std::numeric_limits<double>::epsilon();
  EXPECT_LE(worst_sin, kUlpOfOne);
  EXPECT_LE(worst_cos, kUlpOfOne);
}

TEST(AngleSeries, SincosOfAdvanceBeyondItsReachIsLibms) {
  for (const double y : {1.2000001, -1.3, 2.0, 3.5, -10.0, 1e6}) {
    double s = 0.0;
    double c = 0.0;
    sincos_of_advance(y, s, c);
    EXPECT_EQ(s, std::sin(y)) << y;
    EXPECT_EQ(c, std::cos(y)) << y;
  }
  double s = 0.0;
  double c = 0.0;
  sincos_of_advance(std::numeric_limits<double>::quiet_NaN(), s, c);
  EXPECT_TRUE(std::isnan(s));
  EXPECT_TRUE(std::isnan(c));
}
