// SPDX-License-Identifier: GPL-3.0-or-later
// The edge fit's loop over a window's crossings is cut into segments where a run can change
// (a turnaround passed, the ring's wrap), at most eight cuts; a window with more (spurious
// turnarounds: a chattering decoder) is visited a segment per crossing instead. Both ways
// must add the same rows in the same order: spurious turnarounds that leave the applied sum
// as it was change no run, so a stripper that sees them must fit that window exactly as one
// that does not.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "rlgc/core/compensator/dither_stripper.hpp"
#include "rlgc/core/compensator/edge_fit.hpp"

using namespace rlgc;

namespace {

constexpr double kDitherHz = 400.0;
constexpr double kOmega_rad_per_s = 2.0 * M_PI * kDitherHz;
constexpr double kStep_rad = M_PI / 2.0;  // one quadrature level
constexpr double kAmplitude_rad = 120.0;
constexpr double kInput_rad_per_s = 3.0;
constexpr double kPhase0_rad = 0.4;
constexpr int kHalfCycles = 12;
/// The half cycle whose window gets the spurious turnarounds, and how many: with its own two
/// and the next one's they are past the loop's eight cuts.
constexpr int kChatteringHalfCycle = 8;
constexpr int kSpuriousTurns = 9;
/// A spurious turnaround every this many crossings after the window's second turnaround
/// (each at a crossing of its own: each is a cut of its own).
constexpr int kCrossingsBetweenSpurious = 3;

double psi(double t) { return kInput_rad_per_s * t + kAmplitude_rad * std::sin(kOmega_rad_per_s * t + kPhase0_rad); }
double psi_rate(double t) {
  return kInput_rad_per_s + kAmplitude_rad * kOmega_rad_per_s * std::cos(kOmega_rad_per_s * t + kPhase0_rad);
}

template <typename F>
double bisect(F&& f, double a, double b) {
  const bool rising = f(a) < 0.0;
  for (int it = 0; it < 200 && a < b; ++it) {
    const double m = 0.5 * (a + b);
    if (m == a || m == b) break;
    if ((f(m) < 0.0) == rising) {
      a = m;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

struct Fits final : EdgeFitLog {
  std::vector<EdgeFit> records;
  void on_fit(const EdgeFit& fit) override { records.push_back(fit); }
};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct StripperRun {
  std::vector<EdgeFit> records;
  std::vector<double> spurious_s;
};

/// Feeds the dither's exact crossings and turnarounds; with `chatter`, kSpuriousTurns more
/// turnarounds (the applied sum unchanged) right after half cycle kChatteringHalfCycle's
/// second one, inside that half cycle's window.
StripperRun fit(bool chatter) {
  DitherStripper stripper(0);
  StripperRun run;
  Fits log;
  stripper.use_fits(nullptr, &log);
  const double half_s = 0.5 / kDitherHz;
  const auto turn = [&](int k) {
    const double near_s = (M_PI / 2.0 + k * M_PI - kPhase0_rad) / kOmega_rad_per_s;
    return bisect(psi_rate, near_s - 0.1 * half_s, near_s + 0.1 * half_s);
  };
  double from_s = turn(0);
  for (int k = 1; k <= kHalfCycles; ++k) {
    stripper.on_turnaround(from_s, 0.0, kDitherHz);
    const double to_s = turn(k);
    const int direction = psi(to_s) > psi(from_s) ? 1 : -1;
    auto level = static_cast<long>(direction > 0 ? std::floor(psi(from_s) / kStep_rad) + 1
                                                 : std::ceil(psi(from_s) / kStep_rad) - 1);
    int spurious = 0;
    double previous_s = from_s;
    for (int crossing = 0;; level += direction, ++crossing) {
      const double target = static_cast<double>(level) * kStep_rad;
      if ((psi(to_s) - target) * direction < 0.0) break;
      const double t = bisect([&](double x) { return psi(x) - target; }, from_s, to_s);
      // Half cycle k + 1 begins at the second turnaround of half cycle k's window.
      if (chatter && k == kChatteringHalfCycle + 1 && spurious < kSpuriousTurns && crossing > 0 &&
          crossing % kCrossingsBetweenSpurious == 0) {
        run.spurious_s.push_back(0.5 * (previous_s + t));
        stripper.on_turnaround(run.spurious_s.back(), 0.0, kDitherHz);
        ++spurious;
      }
      stripper.on_crossing(t, target);
      previous_s = t;
    }
    from_s = to_s;
  }
  run.records = log.records;
  return run;
}

}  // namespace

TEST(DitherStripperSegments, ASegmentPerCrossingFitsAsTheSegmentsDo) {
  const StripperRun plain = fit(false);
  const StripperRun chattering = fit(true);
  // Windows are logged in order, dropped ones too; half cycle k is the window between
  // turnarounds k − 1 and k. Up to the chattering one both strippers saw the same half
  // cycles (after it the spurious turnarounds open windows of their own).
  const std::size_t chattering_index = kChatteringHalfCycle - 1;
  ASSERT_GT(plain.records.size(), chattering_index);
  ASSERT_GT(chattering.records.size(), chattering_index);
  // Every spurious turnaround lies inside the chattering window: more cuts than the loop
  // keeps (its two turnarounds and nine more).
  const EdgeFit& window = chattering.records[chattering_index];
  ASSERT_EQ(chattering.spurious_s.size(), static_cast<std::size_t>(kSpuriousTurns));
  for (const double t : chattering.spurious_s) {
    EXPECT_GT(t, window.turn_after_s);
    EXPECT_LT(t, window.centre_s + 0.5 / kDitherHz);
  }
  for (std::size_t i = 0; i <= chattering_index; ++i) {
    const EdgeFit& a = plain.records[i];
    const EdgeFit& b = chattering.records[i];
    SCOPED_TRACE(::testing::Message() << "window " << i);
    ASSERT_EQ(a.turn_before_s, b.turn_before_s);
    ASSERT_EQ(a.outcome, b.outcome);
    EXPECT_EQ(a.points, b.points);
    EXPECT_EQ(a.runs, b.runs);
    EXPECT_TRUE(same_bits(a.centre_s, b.centre_s)) << a.centre_s << " " << b.centre_s;
    EXPECT_TRUE(same_bits(a.c0_psi_rad, b.c0_psi_rad)) << a.c0_psi_rad << " " << b.c0_psi_rad;
    for (std::size_t r = 0; r < a.runs && r < a.run_weight.size(); ++r) {
      EXPECT_TRUE(same_bits(a.run_weight[r], b.run_weight[r]));
    }
  }
  EXPECT_EQ(window.outcome, EdgeFit::Outcome::sample);
}
