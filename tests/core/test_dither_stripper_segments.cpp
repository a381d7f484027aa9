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
#include "support/exact_crossings.hpp"

using namespace rlgc;

namespace {

constexpr int kHalfCycles = 12;
/// The half cycle whose window gets the spurious turnarounds, and how many: with its own two
/// and the next one's they are past the loop's eight cuts.
constexpr int kChatteringHalfCycle = 8;
constexpr std::size_t kSpuriousTurns = 9;
/// A spurious turnaround every this many crossings after the window's second turnaround
/// (each at a crossing of its own: each is a cut of its own).
constexpr int kCrossingsBetweenSpurious = 3;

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
  test::FitRecords log;
  stripper.use_fits(nullptr, &log);
  const test::SineDither dither;
  int crossing = 0;  // of the half cycle
  int half_cycle = 0;
  double previous_s = 0.0;
  test::feed_half_cycles(stripper, dither, kHalfCycles, [&](int k, double t) {
    if (k != half_cycle) {
      half_cycle = k;
      crossing = 0;
    }
    // Half cycle k + 1 begins at the second turnaround of half cycle k's window.
    if (chatter && k == kChatteringHalfCycle + 1 && run.spurious_s.size() < kSpuriousTurns && crossing > 0 &&
        crossing % kCrossingsBetweenSpurious == 0) {
      run.spurious_s.push_back(0.5 * (previous_s + t));
      stripper.on_turnaround(run.spurious_s.back(), 0.0, dither.dither_hz);
    }
    previous_s = t;
    ++crossing;
  });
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
  ASSERT_EQ(chattering.spurious_s.size(), kSpuriousTurns);
  for (const double t : chattering.spurious_s) {
    EXPECT_GT(t, window.turn_after_s);
    EXPECT_LT(t, window.centre_s + test::SineDither{}.half_s());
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
