// SPDX-License-Identifier: GPL-3.0-or-later
// The edge fit's centre: each window is fitted again, centred on the zero of the dither it
// found, until the centre moves less than 1e-4 of a half period, or, started from the last
// window's zero where that prediction held, fitted once and sampled at the zero that fit
// finds (within 2e-6 of a half period of its centre). A dither whose amplitude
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

/// The stripper fed kHalfCycles half cycles of the swinging dither, with this distortion, its
/// every fit logged: the crossings of every level between two turnarounds, exact (no card
/// tick: the centre's error is the fit's alone).
struct Fitted {
  test::SineDither dither;
  DitherStripper stripper{0};
  test::FitRecords log;
  explicit Fitted(double distortion, void (*shape)(test::SineDither&) = nullptr) {
    dither.swing = kSwing;
    dither.distortion = distortion;
    if (shape != nullptr) shape(dither);
    stripper.use_fits(nullptr, &log);
    test::feed_half_cycles(stripper, dither, kHalfCycles, [](int, double) {});
  }
  Fitted(const Fitted&) = delete;
  Fitted& operator=(const Fitted&) = delete;
};

}  // namespace

TEST(DitherStripperCentre, TheFitEndsCentredOnTheDithersZero) {
  const Fitted fitted(0.0);
  const test::FitRecords& log = fitted.log;
  const test::SineDither& dither = fitted.dither;
  ASSERT_GT(log.records.size(), static_cast<std::size_t>(kHalfCycles - 10));
  // The turnarounds' midpoint is off the zero by up to 3.7 µs (what the passes correct); the
  // centre the fit ends on is within 0.1 ns of it in every window: 0.022 ns here, where each
  // window starts from the last one's zero and a half period (0.22 ns from the midpoint, in
  // three passes; 4.6 ns when re-centring stops after its first step).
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
  EXPECT_LT(worst_centre_s, 1e-10);
}

TEST(DitherStripperCentre, AWindowStartedFromTheLastOnesZeroIsFittedOnce) {
  // Started from its turnarounds' midpoint, µs off the zero, a window takes three passes: the
  // first moves its centre by µs, the second by ns, the third is the sample's. Started half a
  // period after the last window's zero, ns off its own, its first fit is the sample's, taken
  // at the zero that fit finds.
  const Fitted fitted(0.0);
  const DitherStripper& stripper = fitted.stripper;
  const std::uint64_t windows = stripper.windows_fitted();
  ASSERT_GT(windows, static_cast<std::uint64_t>(kHalfCycles - 10));
  std::printf("%llu windows, %llu fits\n", static_cast<unsigned long long>(windows),
              static_cast<unsigned long long>(stripper.fit_passes()));
  // The first window reaches before the first crossing (dropped, one fit), the second has no
  // last one to start from (three), and the third has no held prediction before it (two).
  EXPECT_LE(stripper.fit_passes(), windows + 4);
  EXPECT_GE(stripper.fit_passes(), windows);
}

TEST(DitherStripperCentre, APredictionTakesTheZerosSpacingNotTheToldPeriod) {
  // The dither runs 0.01 Hz above the frequency the stripper is told (a measured frequency
  // not yet settled, or a drifting resonance): half a told period after the last zero is 31 ns
  // early, past what a single fit samples at. The zeros' own spacing places each window, so
  // each is still fitted once: 203 fits for 198 windows (398 when the prediction took the
  // told period), the centre within 0.43 ns of its zero either way (the told carrier's).
  Fitted fitted(0.0, [](test::SineDither& d) { d.step_hz = 0.01; });
  const DitherStripper& stripper = fitted.stripper;
  ASSERT_GT(stripper.windows_fitted(), static_cast<std::uint64_t>(kHalfCycles - 10));
  std::printf("%llu windows, %llu fits\n", static_cast<unsigned long long>(stripper.windows_fitted()),
              static_cast<unsigned long long>(stripper.fit_passes()));
  EXPECT_LE(stripper.fit_passes(), stripper.windows_fitted() + 6);
  double worst_centre_s = 0.0;
  for (const EdgeFit& f : fitted.log.records) {
    if (f.outcome == EdgeFit::Outcome::sample) {
      worst_centre_s = std::max(worst_centre_s, std::abs(f.centre_s - fitted.dither.zero_near_s(f.centre_s)));
    }
  }
  std::printf("centre within %.3g s of its zero\n", worst_centre_s);
  EXPECT_LT(worst_centre_s, 1e-9);
}

TEST(DitherStripperCentre, TheSampleIsTheDitherFreePhaseAtItsTime) {
  // A fast input (20 000 rad/s) under the swinging dither, whose frequency steps by 5e-4 Hz a
  // quarter of the way in: the zeros' spacing shrinks by 1.6 ns at once, and the spacing the
  // predictions follow takes tens of windows to catch up, so those windows' predictions miss
  // their zeros by up to 1.6 ns, within what a single fit samples at; each such fit finds its
  // zero there. The sample is taken at that zero's time, so its value must be the dither-free
  // phase there, as a fit centred on the zero gives it. Measured, over the windows clear of
  // the step: at most 6.8e-6 rad, as when every window is fitted again centred on its zero
  // (the swing's own misfit); the one fit's value at its own centre given at the zero's time,
  // 2.9e-5.
  test::SineDither dither;
  dither.swing = kSwing;
  dither.input_rad_per_s = 20000.0;
  dither.step_hz = 5e-4;
  dither.step_at_s = kHalfCycles * dither.half_s() / 4.0;
  DitherStripper stripper{0};
  test::FitRecords log;
  stripper.use_fits(nullptr, &log);
  test::feed_half_cycles(stripper, dither, kHalfCycles, [](int, double) {});
  double worst_rad = 0.0;
  double worst_miss_s = 0.0;
  int samples = 0;
  for (std::size_t i = 1; i < log.records.size(); ++i) {
    const EdgeFit& last = log.records[i - 1];
    const EdgeFit& f = log.records[i];
    if (last.outcome != EdgeFit::Outcome::sample || f.outcome != EdgeFit::Outcome::sample) continue;
    // A window over the step is not one dither frequency: the model misfits it.
    if (std::abs(f.centre_s - dither.step_at_s) < 1.5 * dither.half_s()) continue;
    const double error_rad = f.c0_psi_rad - dither.input_rad_per_s * f.centre_s;  // the dither is 0 there
    worst_rad = std::max(worst_rad, std::abs(error_rad));
    worst_miss_s = std::max(worst_miss_s, std::abs(f.centre_s - last.centre_s - dither.half_s()));
    ++samples;
  }
  ASSERT_GT(samples, kHalfCycles - 10);
  std::printf("%d windows, %llu fits, spacings off the half period by up to %.3g s, the samples' error up to %.3g rad\n",
              samples, static_cast<unsigned long long>(stripper.fit_passes()), worst_miss_s, worst_rad);
  EXPECT_GT(worst_miss_s, 1e-9);
  EXPECT_LE(stripper.fit_passes(), stripper.windows_fitted() + 8);
  EXPECT_LT(worst_rad, 1.2e-5);
}

TEST(DitherStripperCentre, TheCarrierIsTheZerosOwnFrequencyNotTheToldOne) {
  // The dither runs 0.05 Hz (125 ppm) above what the stripper is told: a measured frequency,
  // a mean since the start, lags a resonance that moves by that as the gyro warms. A carrier
  // that far off is outside the model wherever the amplitude moves within the window (here
  // it swings): with the told frequency the samples were off the dither-free phase by up to
  // 6.7e-4 rad. The carrier follows the zeros' own spacing once two windows give
  // it: past the first four windows the error is the swing's own misfit, 7.0e-6 rad at most,
  // as when the stripper is told the true frequency.
  test::SineDither dither;
  dither.swing = kSwing;
  dither.input_rad_per_s = 20000.0;
  dither.step_hz = 0.05;
  dither.step_at_s = 0.0;
  DitherStripper stripper{0};
  test::FitRecords log;
  stripper.use_fits(nullptr, &log);
  test::feed_half_cycles(stripper, dither, kHalfCycles, [](int, double) {});
  constexpr std::size_t kSettling = 4;
  double worst_rad = 0.0;
  int samples = 0;
  for (std::size_t i = kSettling; i < log.records.size(); ++i) {
    const EdgeFit& f = log.records[i];
    if (f.outcome != EdgeFit::Outcome::sample) continue;
    worst_rad = std::max(worst_rad, std::abs(f.c0_psi_rad - dither.input_rad_per_s * f.centre_s));
    ++samples;
  }
  ASSERT_GT(samples, kHalfCycles - 10);
  std::printf("%d windows past the first %zu: the samples' error up to %.3g rad\n", samples, kSettling, worst_rad);
  EXPECT_LT(worst_rad, 1.2e-5);
}

TEST(DitherStripperCentre, ADistortedDitherTakesASecondCentringPassWithItsEnvelope) {
  // A third harmonic of 3 % (a stiffening flexure). The first pass fits it freely, a quadratic
  // envelope where the dither's is cubic: the sample's pass must follow an envelope fitted with
  // the harmonic as the sample models it (a second centring pass), even where the first pass
  // moved the centre less than the 125 ns that ends the centring. Its samples' RMS error
  // against the dither-free phase: 1.6e-5 rad, 4.2e-5 without that pass.
  const Fitted fitted(0.03);
  const DitherStripper& stripper = fitted.stripper;
  double sum_sq_rad2 = 0.0;
  int samples = 0;
  for (const EdgeFit& f : fitted.log.records) {
    if (f.outcome != EdgeFit::Outcome::sample) continue;
    const double error_rad = f.c0_psi_rad - fitted.dither.input_rad_per_s * f.centre_s;  // the dither is 0 there
    sum_sq_rad2 += error_rad * error_rad;
    ++samples;
  }
  ASSERT_GT(samples, kHalfCycles - 10);
  const double rms_rad = std::sqrt(sum_sq_rad2 / samples);
  std::printf("%d windows, %llu fits, the samples' RMS error %.3g rad\n", samples,
              static_cast<unsigned long long>(stripper.fit_passes()), rms_rad);
  EXPECT_GE(stripper.fit_passes(), 3 * stripper.windows_fitted());
  EXPECT_LT(rms_rad, 2.5e-5);
}
