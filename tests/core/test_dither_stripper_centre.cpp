// SPDX-License-Identifier: GPL-3.0-or-later
// The edge fit's centre: each window is fitted again, centred on the zero of the dither it
// found, until the centre moves less than 1e-4 of a half period. A dither whose amplitude
// changes within the window puts its turnarounds asymmetrically, µs off the zero, and leaves
// the fit's envelopes inexact, so the centre converges over passes: the one the fit ends on
// must be the dither's zero to within what the converged fit gives, not where a pass stopped
// short of it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "rlgc/core/compensator/dither_stripper.hpp"
#include "rlgc/core/compensator/edge_fit.hpp"
#include "support/exact_crossings.hpp"

using namespace rlgc;

namespace {

/// The amplitude swings by ±10 % at 37 Hz: 0.6 rad of its cycle in a window, more curvature
/// than the window's cubic follows exactly.
constexpr double kSwing = 0.1;
constexpr int kHalfCycles = 200;

}  // namespace

TEST(DitherStripperCentre, TheFitEndsCentredOnTheDithersZero) {
  DitherStripper stripper(0);
  test::FitRecords log;
  stripper.use_fits(nullptr, &log);
  test::SineDither dither;
  dither.swing = kSwing;
  // The crossings of every level between two turnarounds, exact (no card tick: the centre's
  // error is the fit's alone).
  test::feed_half_cycles(stripper, dither, kHalfCycles, [](int, double) {});
  ASSERT_GT(log.records.size(), static_cast<std::size_t>(kHalfCycles - 10));
  // The turnarounds' midpoint is off the zero by up to 3.7 µs (what the passes correct); the
  // centre the fit ends on is within 1 ns of it in every window: 0.22 ns here, 0.02 ns with
  // every pass taken, 4.6 ns when re-centring stops after its first step.
  double worst_midpoint_s = 0.0;
  double worst_centre_s = 0.0;
  int samples = 0;
  for (const EdgeFit& f : log.records) {
    // The first window reaches before the first crossing: dropped.
    if (f.outcome == EdgeFit::Outcome::dropped) continue;
    ASSERT_EQ(f.outcome, EdgeFit::Outcome::sample);
    const double zero_s = dither.zero_near_s(f.centre_s);
    worst_midpoint_s = std::max(worst_midpoint_s, std::abs(0.5 * (f.turn_before_s + f.turn_after_s) - zero_s));
    worst_centre_s = std::max(worst_centre_s, std::abs(f.centre_s - zero_s));
    ++samples;
  }
  std::printf("%d windows: midpoint off the zero by up to %.3g s, the fit's centre by up to %.3g s\n", samples,
              worst_midpoint_s, worst_centre_s);
  EXPECT_GT(samples, kHalfCycles - 10);
  EXPECT_GT(worst_midpoint_s, 1e-6);
  EXPECT_LT(worst_centre_s, 1e-9);
}
