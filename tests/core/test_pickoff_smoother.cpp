// SPDX-License-Identifier: GPL-3.0-or-later
// The pick-off angle's crossing times fitted over neighbouring periods: the card's tick
// rounding averaged out for a smooth dither, nothing changed for a dither whose phase wanders
// (or with the fit off), nothing lost or reordered.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "rlgc/core/compensator/pickoff_smoother.hpp"
#include "rlgc/core/event.hpp"

using namespace rlgc;

namespace {

constexpr double kTick_s = 10e-9;            // a 100 MHz card
constexpr double kDitherHz = 415.0;          // 120 481.93 ticks a half period: rounding walks
constexpr double kBeatRate_rad_per_s = 9.3e5;  // the 28 cm gyro's beat at 100 deg/s
constexpr double kOffset_s = 3.7e-6;         // a pick-off comparator offset: rising late, falling early

struct Crossings {
  std::vector<AngleSample> stamped;  // as the compensator makes them: ψ at the stamped time
  std::vector<double> true_psi;      // ψ at the dither's true zero crossing
  std::vector<double> rate;
  std::vector<Edge> direction;
  double dither_hz = kDitherHz;
};

/// Zero crossings of a dither at `dither_hz` (its phase wandering by `phase_walk_s` RMS per
/// half period), stamped to the tick after `jitter_s` RMS of timing jitter; the slow input
/// angle ψ_true advances 0.01 rad per half period.
Crossings crossings(std::size_t n, double phase_walk_s = 0.0, unsigned seed = 1, double dither_hz = kDitherHz,
                    double jitter_s = 0.0) {
  Crossings c;
  c.dither_hz = dither_hz;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> walk(0.0, phase_walk_s);
  std::normal_distribution<double> jitter(0.0, jitter_s);
  double wander_s = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const bool rising = k % 2 == 0;
    if (phase_walk_s > 0.0) wander_s += walk(rng);
    const double t_true = 0.0123 + static_cast<double>(k) / (2.0 * dither_hz) + (rising ? kOffset_s : -kOffset_s) +
                          wander_s;
    const double t_stamped = std::floor((t_true + (jitter_s > 0.0 ? jitter(rng) : 0.0)) / kTick_s) * kTick_s;
    const double rate = rising ? kBeatRate_rad_per_s : -kBeatRate_rad_per_s;
    const double psi_true = 0.01 * static_cast<double>(k);
    const double psi = psi_true + rate * (t_stamped - t_true);
    c.stamped.push_back(AngleSample{0, t_stamped, psi, psi - 0.5, k == 0, 0});
    c.true_psi.push_back(psi_true);
    c.rate.push_back(rate);
    c.direction.push_back(rising ? Edge::rising : Edge::falling);
  }
  return c;
}

std::vector<AngleSample> smooth(const Crossings& c, PickoffSmoother& s) {
  std::vector<AngleSample> out;
  for (std::size_t k = 0; k < c.stamped.size(); ++k) s.push(c.stamped[k], c.rate[k], c.dither_hz, out);
  s.flush(out);
  return out;
}

/// RMS error about each direction's mean: a constant offset per direction (the card's rounding
/// down by half a tick on average, like a comparator's offset) is not what the fit removes.
double rms_error(const std::vector<AngleSample>& samples, const Crossings& c) {
  double sum[2] = {0.0, 0.0};
  double sum2[2] = {0.0, 0.0};
  double n[2] = {0.0, 0.0};
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const int d = c.direction[k] == Edge::rising ? 1 : 0;
    const double e = samples[k].uncompensated_rad - c.true_psi[k];
    sum[d] += e;
    sum2[d] += e * e;
    n[d] += 1.0;
  }
  double var = 0.0;
  for (int d = 0; d < 2; ++d) var += sum2[d] - sum[d] * sum[d] / n[d];
  return std::sqrt(var / (n[0] + n[1]));
}

PickoffSmoothing card_settings(int half_width = 8) {
  PickoffSmoothing s;
  s.half_width_periods = half_width;
  s.tick_s = kTick_s;
  return s;
}

}  // namespace

TEST(PickoffSmoother, AveragesTheTickRoundingOfASmoothDither) {
  // Rising and falling crossings 7.4 µs apart from the half-period grid (the comparator's
  // offset): were they fitted together, the residual would be microseconds and every stamp
  // kept. The smoother is not told which is which; their times say it.
  const Crossings c = crossings(4000);
  PickoffSmoother s(card_settings());
  const std::vector<AngleSample> out = smooth(c, s);
  ASSERT_EQ(out.size(), c.stamped.size());
  const double raw = rms_error(c.stamped, c);
  // The rounding: a tick's uniform error, 2.9 ns RMS about its mean, times the beat rate.
  EXPECT_NEAR(raw, kBeatRate_rad_per_s * kTick_s / std::sqrt(12.0), 0.1 * raw);
  const double fitted = rms_error(out, c);
  EXPECT_LT(fitted, 0.25 * raw) << "raw " << raw << " rad, fitted " << fitted << " rad";
  EXPECT_EQ(s.smoothed(), c.stamped.size());
  EXPECT_EQ(s.kept_raw(), 0U);
  // The compensated angle moves with the uncompensated one (no turnaround between).
  for (std::size_t k = 0; k < out.size(); ++k) {
    EXPECT_NEAR(out[k].uncompensated_rad - out[k].compensated_rad, 0.5, 1e-9);
    EXPECT_NEAR(out[k].time_s, c.stamped[k].time_s, kTick_s);
  }
}

TEST(PickoffSmoother, KeepsTheStampedTimesOfADitherWhosePhaseWanders) {
  // 50 ns RMS of phase walk per half period: the crossings are not a smooth sequence on the
  // tick's scale, so moving a sample to a fitted time would add error, not remove it.
  const Crossings c = crossings(4000, 50e-9);
  PickoffSmoother s(card_settings());
  const std::vector<AngleSample> out = smooth(c, s);
  ASSERT_EQ(out.size(), c.stamped.size());
  EXPECT_EQ(s.smoothed(), 0U);
  EXPECT_EQ(s.kept_raw(), c.stamped.size());
  for (std::size_t k = 0; k < out.size(); ++k) {
    EXPECT_EQ(out[k].time_s, c.stamped[k].time_s);
    EXPECT_EQ(out[k].uncompensated_rad, c.stamped[k].uncompensated_rad);
  }
}

TEST(PickoffSmoother, KeepsTheStampsWhenTheirRoundingIsNoiseNotAWalk) {
  // 400 Hz on 100 MHz: a half period is 125 000 ticks, so the rounding would be one constant
  // per direction, but 1 ns of jitter makes it noise from crossing to crossing (the residuals
  // of each fit anti-correlated, −0.18). Averaged over ±8 periods that noise would be shared
  // by neighbouring samples — a bump in the Allan curve read as random walk — so the stamps
  // stay, bar the first few fits before the pooled correlation has settled.
  const Crossings c = crossings(4000, 0.0, 1, 400.0, 1e-9);
  PickoffSmoother s(card_settings());
  const std::vector<AngleSample> out = smooth(c, s);
  ASSERT_EQ(out.size(), c.stamped.size());
  EXPECT_LT(s.smoothed(), c.stamped.size() / 100);
  EXPECT_EQ(s.smoothed() + s.kept_raw(), c.stamped.size());
  // The same jitter on the walking rounding of a 415 Hz dither: still smoothed.
  const Crossings w = crossings(4000, 0.0, 1, kDitherHz, 1e-9);
  PickoffSmoother sw(card_settings());
  const std::vector<AngleSample> wout = smooth(w, sw);
  EXPECT_GT(sw.smoothed(), w.stamped.size() * 95 / 100);
  EXPECT_LT(rms_error(wout, w), 0.5 * rms_error(w.stamped, w));
}

TEST(PickoffSmoother, RefusesAHalfWidthBeyondItsMaximum) {
  // A fit holds at most 2·64 + 1 same-direction crossings (the flags' bound, checked again
  // where a configuration that did not come through the flags arrives).
  EXPECT_THROW(PickoffSmoother(card_settings(PickoffSmoothing::kMaxHalfWidth_periods + 1)), std::invalid_argument);
  EXPECT_NO_THROW(PickoffSmoother(card_settings(PickoffSmoothing::kMaxHalfWidth_periods)));
}

TEST(PickoffSmoother, OffPassesEverySampleThroughAtOnce) {
  const Crossings c = crossings(100);
  PickoffSmoother s(card_settings(0));
  std::vector<AngleSample> out;
  for (std::size_t k = 0; k < c.stamped.size(); ++k) {
    s.push(c.stamped[k], c.rate[k], kDitherHz, out);
    ASSERT_EQ(out.size(), k + 1);
    EXPECT_EQ(out[k].uncompensated_rad, c.stamped[k].uncompensated_rad);
  }
}

TEST(PickoffSmoother, HoldsOnlyItsSpanAndLosesNothingAcrossAFlush) {
  // A break in the middle (a gap): each side is fitted with its own crossings only; every
  // sample comes out once, in order, the reset flag where it was.
  const Crossings c = crossings(600);
  PickoffSmoother s(card_settings());
  std::vector<AngleSample> out;
  const std::size_t half_width = 8;
  for (std::size_t k = 0; k < c.stamped.size(); ++k) {
    if (k == 300) s.flush(out);
    s.push(c.stamped[k], c.rate[k], kDitherHz, out);
    // Held: at most the span ahead of the oldest unemitted sample, both directions.
    const std::size_t pushed = k + 1;
    EXPECT_LE(pushed - out.size(), 2 * half_width + 3) << "at " << k;
  }
  s.flush(out);
  ASSERT_EQ(out.size(), c.stamped.size());
  for (std::size_t k = 1; k < out.size(); ++k) EXPECT_LT(out[k - 1].time_s, out[k].time_s);
  EXPECT_TRUE(out[0].after_reset);
  EXPECT_EQ(s.smoothed(), c.stamped.size());
  EXPECT_LT(rms_error(out, c), 0.5 * rms_error(c.stamped, c));
}
