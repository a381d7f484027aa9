// SPDX-License-Identifier: GPL-3.0-or-later
// Where the comparators really switch within a fringe, learned from the crossings around the
// pick-offs: the pattern a detector's offsets and quadrature error put on the levels comes
// back (less its mean, which no timing can see) through the card's tick rounding, in both
// directions of travel; runs that are not a clean stretch of the beat are refused.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numeric>
#include <vector>

#include "rlgc/core/compensator/level_pattern.hpp"
#include "rlgc/core/units.hpp"

using namespace rlgc;

namespace {

constexpr double kTick_s = 10e-9;              // a 100 MHz card
constexpr double kBeatRate_rad_per_s = 9.3e5;  // the 28 cm gyro's beat at 100 deg/s
constexpr double kCurvature_rad_per_s3 = -4e10;  // the dither's rate is at its extreme: ψ⃛ only
constexpr int kSide = LevelPattern::kSideCrossings;

/// ψ(u) around a pick-off at u = 0, where ψ = psi0: nearly linear at the beat's peak rate.
double psi_at(double u_s, double psi0, int direction) {
  return psi0 + direction * (kBeatRate_rad_per_s * u_s + kCurvature_rad_per_s3 * u_s * u_s * u_s / 6.0);
}

/// The crossings around one pick-off at `tp_s`: the level L is crossed where ψ = L·step + δ(L),
/// stamped to the card's tick. `direction` +1: ψ increasing.
std::vector<Crossing> around_pickoff(double tp_s, double psi0, int direction, double step,
                                     const std::array<double, 4>& delta, int levels) {
  std::vector<Crossing> out;
  const auto nearest = static_cast<std::int64_t>(std::floor(psi0 / step));
  for (std::int64_t k = -kSide - 2; k <= kSide + 2; ++k) {
    const std::int64_t level = direction > 0 ? nearest + 1 + k : nearest - k;
    const double target = static_cast<double>(level) * step + delta[static_cast<std::size_t>(level_in_fringe(level, levels))];
    double u = (target - psi0) / (direction * kBeatRate_rad_per_s);
    for (int it = 0; it < 6; ++it) {
      const double rate = direction * (kBeatRate_rad_per_s + 0.5 * kCurvature_rad_per_s3 * u * u);
      u -= (psi_at(u, psi0, direction) - target) / rate;
    }
    out.push_back(Crossing{std::round((tp_s + u) / kTick_s) * kTick_s, level});
  }
  // Time order (a decreasing ψ meets the levels in the same time order as it was built).
  return out;
}

/// The pattern less its mean: all that timing can tell.
std::array<double, 4> centred(std::array<double, 4> d, int levels) {
  const double mean = std::accumulate(d.begin(), d.begin() + levels, 0.0) / levels;
  for (int m = 0; m < levels; ++m) d[static_cast<std::size_t>(m)] -= mean;
  return d;
}

/// Feeds `n` pick-offs, directions alternating, ψ at the pick-off wandering through the fringe.
void feed(LevelPattern& p, int n, double step, const std::array<double, 4>& delta, int levels) {
  for (int i = 0; i < n; ++i) {
    const double tp = 0.01 + i * 1.25e-3;
    const double psi0 = 1000.0 + 0.37 * i;  // a different place in the fringe each time
    const int direction = i % 2 == 0 ? 1 : -1;
    const std::vector<Crossing> c = around_pickoff(tp, psi0, direction, step, delta, levels);
    EXPECT_TRUE(p.add(c, tp)) << "pick-off " << i;
  }
}

}  // namespace

TEST(LevelPattern, LearnsTheOffsetsAndQuadratureErrorOfTwoComparators) {
  // A switching at +5 % and B at −3 % of the amplitude, B 0.1 rad out of quadrature: levels
  // 0 and 2 (A's) move by ∓asin(0.05), 1 and 3 (B's) by ±asin(−0.03) − 0.1.
  const double oa = std::asin(0.05);
  const double ob = std::asin(-0.03);
  const double q = 0.1;
  const std::array<double, 4> delta{-oa, ob - q, oa, -ob - q};
  LevelPattern p(kPi / 2.0);
  EXPECT_EQ(p.levels_per_fringe(), 4);
  feed(p, 400, kPi / 2.0, delta, 4);
  EXPECT_EQ(p.pickoffs(), 400U);
  EXPECT_EQ(p.fits(), (400U + LevelPattern::kFitEvery - 1) / LevelPattern::kFitEvery);
  const std::array<double, 4> want = centred(delta, 4);
  for (int m = 0; m < 4; ++m) {
    // One fit's coefficients carry ≈ 1 mrad of the tick's rounding; 134 average it to ≈ 0.1.
    EXPECT_NEAR(p.error_rad(m), want[static_cast<std::size_t>(m)], 2e-4) << "level " << m;
    EXPECT_NEAR(p.error_rad(m + 4 * 7), want[static_cast<std::size_t>(m)], 2e-4) << "a fringe later";
    EXPECT_NEAR(p.error_rad(m - 4 * 3), want[static_cast<std::size_t>(m)], 2e-4) << "negative levels";
  }
  EXPECT_NEAR(p.phase_rad(5), 5 * kPi / 2.0 + want[1], 2e-4);
  // The part the joint fit takes: B's levels against A's.
  EXPECT_NEAR(p.quadrature_error_rad(), q, 4e-4);
  // Read back as the detector's constants.
  const auto r = p.readout();
  ASSERT_TRUE(r && r->offset_b);
  EXPECT_NEAR(r->quadrature_error_rad, q, 4e-4);
  EXPECT_NEAR(r->offset_a, 0.05, 2e-4);
  EXPECT_NEAR(*r->offset_b, -0.03, 2e-4);
}

TEST(LevelPattern, CleanComparatorsLeaveTheLevelsWhereTheyAre) {
  LevelPattern p(kPi / 2.0);
  feed(p, 400, kPi / 2.0, {}, 4);
  for (int m = 0; m < 4; ++m) EXPECT_NEAR(p.error_rad(m), 0.0, 2e-4);
}

TEST(LevelPattern, IsAppliedOnlyOnceEnoughFitsAreIn) {
  const std::array<double, 4> delta{0.0, -0.2, 0.0, -0.2};
  LevelPattern p(kPi / 2.0);
  const auto before_min = static_cast<int>((LevelPattern::kMinFits - 1) * LevelPattern::kFitEvery);
  feed(p, before_min, kPi / 2.0, delta, 4);
  EXPECT_EQ(p.fits(), LevelPattern::kMinFits - 1);
  for (int m = 0; m < 4; ++m) EXPECT_EQ(p.error_rad(m), 0.0);
  EXPECT_EQ(p.errors_rad(), (std::array<double, 4>{}));
  EXPECT_EQ(p.quadrature_error_rad(), 0.0);
  EXPECT_FALSE(p.readout());
  feed(p, static_cast<int>(LevelPattern::kFitEvery), kPi / 2.0, delta, 4);
  EXPECT_EQ(p.fits(), LevelPattern::kMinFits);
  EXPECT_NEAR(p.error_rad(1), -0.1, 1e-3);
  EXPECT_NEAR(p.errors_rad()[0], 0.1, 1e-3);
  EXPECT_NEAR(p.quadrature_error_rad(), 0.2, 2e-3);
}

TEST(LevelPattern, OneComparatorHasTwoLevelsAFringe) {
  const double oa = std::asin(0.04);
  const std::array<double, 4> delta{-oa, oa, 0.0, 0.0};
  LevelPattern p(kPi);
  EXPECT_EQ(p.levels_per_fringe(), 2);
  feed(p, 400, kPi, delta, 2);
  EXPECT_NEAR(p.error_rad(0), -oa, 2e-4);
  EXPECT_NEAR(p.error_rad(1), oa, 2e-4);
  EXPECT_NEAR(p.error_rad(-3), oa, 2e-4);
  EXPECT_EQ(p.quadrature_error_rad(), 0.0);
  const auto r = p.readout();
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->offset_a, 0.04, 2e-4);
  EXPECT_FALSE(r->offset_b);
}

TEST(LevelPattern, RefusesWhatIsNotACleanStretchOfTheBeat) {
  LevelPattern p(kPi / 2.0);
  const std::vector<Crossing> good = around_pickoff(0.01, 1000.0, 1, kPi / 2.0, {}, 4);
  const double tp = 0.01;
  // A reversal inside: the levels go back.
  std::vector<Crossing> reversed = good;
  const std::size_t turn = reversed.size() / 2 + 2;
  for (std::size_t k = turn + 1; k < reversed.size(); ++k) {
    reversed[k].level = reversed[turn].level - static_cast<std::int64_t>(k - turn);
  }
  EXPECT_FALSE(p.add(reversed, tp));
  // Too few crossings after the pick-off.
  EXPECT_FALSE(p.add(std::span<const Crossing>(good.data(), good.size() / 2 + kSide / 2), tp));
  // Too few before.
  EXPECT_FALSE(p.add(std::span<const Crossing>(good.data() + good.size() / 2 - kSide / 2, good.size() / 2 + kSide / 2), tp));
  // A skipped level (a lost crossing).
  std::vector<Crossing> skipped = good;
  skipped.erase(skipped.begin() + static_cast<std::ptrdiff_t>(skipped.size() / 2 + 2));
  EXPECT_FALSE(p.add(skipped, tp));
  EXPECT_EQ(p.pickoffs(), 0U);
  EXPECT_EQ(p.fits(), 0U);
  const auto beat = p.add(good, tp);
  ASSERT_TRUE(beat);
  EXPECT_EQ(p.pickoffs(), 1U);
  EXPECT_EQ(p.fits(), 1U);
  // ψ and its rate at the pick-off, from the cubic through the tick-rounded crossings.
  EXPECT_NEAR(beat->psi_rad, 1000.0, 2e-3);
  EXPECT_NEAR(beat->rate_rad_per_s / kBeatRate_rad_per_s, 1.0, 1e-3);
}
