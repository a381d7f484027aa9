// SPDX-License-Identifier: GPL-3.0-or-later
// The stripper's two ways in for crossings: a plain stretch handed over at once
// (on_crossings, the compensator's path) must leave exactly what the crossings one by one
// (on_crossing) leave — the same windows fitted at the same crossings, the same samples to
// the bit, the same record of each fit for a replay's cache — for any cut of the stretches, and when a stopped dither brings more crossings
// without a turnaround than the stripper keeps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <span>
#include <vector>

#include "rlgc/core/compensator/dither_stripper.hpp"
#include "rlgc/core/compensator/edge_fit.hpp"

using namespace rlgc;

namespace {

constexpr double kTick_s = 1e-8;           // a 100 MHz card
constexpr double kStep_rad = M_PI / 2.0;   // one quadrature level
constexpr double kDitherHz = 400.0;
constexpr double kDitherAmplitude_rad = 120.0;  // ≈ 19 000 levels per second of half cycle
constexpr double kInput_rad_per_s = 3.0;
constexpr int kHalfCycles = 120;
/// Crossings of the stopped dither, beyond what the stripper keeps (2^16).
constexpr std::int64_t kStoppedCrossings = 70'000;

/// One stretch between turnarounds: crossing ticks of consecutive levels.
struct Stretch {
  double turn_s;  // the turnaround that opens it (or, for the stopped dither, none: −1)
  double applied_rad;
  std::int64_t first_level;
  int direction;
  std::vector<Tick> ticks;
};

/// A dithered gyro's crossings, each level's exact time rounded to the card's tick, then a
/// stopped dither (levels at a steady rate, no turnaround) and the dither again.
std::vector<Stretch> make_stretches() {
  std::vector<Stretch> out;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> step(0.0, 0.02);
  const double half_s = 0.5 / kDitherHz;
  const double w = 2.0 * M_PI * kDitherHz;
  const auto psi = [&](double t) { return kInput_rad_per_s * t + kDitherAmplitude_rad * std::sin(w * t); };
  double applied = 0.0;
  // Half cycle k runs between the dither's extremes (k + ½)·h and (k + 3/2)·h, falling for
  // even k; its levels are crossed in order.
  const auto half_cycle = [&](int k) {
    applied += step(rng);
    const double from_s = (k + 0.5) * half_s;
    const double to_s = from_s + half_s;
    const int direction = k % 2 == 0 ? -1 : 1;
    Stretch s{from_s, applied, 0, direction, {}};
    std::int64_t next = direction > 0 ? static_cast<std::int64_t>(std::floor(psi(from_s) / kStep_rad)) + 1
                                      : static_cast<std::int64_t>(std::ceil(psi(from_s) / kStep_rad)) - 1;
    s.first_level = next;
    for (;; next += direction) {
      const double target = static_cast<double>(next) * kStep_rad;
      if ((psi(to_s) - target) * direction < 0.0) break;
      double a = from_s;
      double b = to_s;
      for (int it = 0; it < 50; ++it) {
        const double m = 0.5 * (a + b);
        if ((psi(m) - target) * direction < 0.0) {
          a = m;
        } else {
          b = m;
        }
      }
      s.ticks.push_back(static_cast<Tick>(std::llround(0.5 * (a + b) / kTick_s)));
    }
    out.push_back(std::move(s));
  };
  for (int k = 0; k < kHalfCycles; ++k) half_cycle(k);
  // The dither stops: far more crossings than the stripper keeps, and no turnaround.
  const double stop_s = (kHalfCycles + 0.5) * half_s;
  constexpr double kStopped_s_per_level = 1e-6;
  Stretch stopped{-1.0, applied, 0, 1, {}};
  for (std::int64_t i = 0; i < kStoppedCrossings; ++i) {
    stopped.ticks.push_back(static_cast<Tick>(std::llround((stop_s + static_cast<double>(i + 1) * kStopped_s_per_level) / kTick_s)));
  }
  out.push_back(std::move(stopped));
  // The dither again, from its first extreme after the stop.
  const double resumed_s = stop_s + static_cast<double>(kStoppedCrossings + 1) * kStopped_s_per_level;
  const int first = static_cast<int>(std::ceil(resumed_s / half_s - 0.5));
  for (int k = first; k < first + kHalfCycles; ++k) half_cycle(k);
  return out;
}

struct Fits final : EdgeFitLog {
  std::vector<EdgeFit> records;
  void on_fit(const EdgeFit& fit) override { records.push_back(fit); }
};

struct Fed {
  std::vector<AngleSample> samples;
  std::vector<EdgeFit> fits;
  std::uint64_t fitted = 0;
  std::uint64_t dropped = 0;
};

/// stretch_cut 0: one by one, leaving out those between hole_from_s and hole_to_s;
/// otherwise each stretch in pieces of 1…stretch_cut crossings.
Fed feed(const std::vector<Stretch>& stretches, int stretch_cut, std::uint64_t seed, double hole_from_s = 0.0,
         double hole_to_s = -1.0) {
  DitherStripper stripper(0);
  Fits log;
  stripper.use_fits(nullptr, &log);
  std::mt19937_64 rng(seed);
  Fed r;
  for (const Stretch& s : stretches) {
    if (s.turn_s >= 0.0) stripper.on_turnaround(s.turn_s, s.applied_rad, kDitherHz);
    if (stretch_cut == 0) {
      for (std::size_t k = 0; k < s.ticks.size(); ++k) {
        const double t = static_cast<double>(s.ticks[k]) * kTick_s;
        if (t >= hole_from_s && t <= hole_to_s) continue;
        stripper.on_crossing(t,
                             static_cast<double>(s.first_level + static_cast<std::int64_t>(k) * s.direction) * kStep_rad);
      }
    } else {
      std::uniform_int_distribution<std::size_t> piece(1, static_cast<std::size_t>(stretch_cut));
      for (std::size_t k = 0; k < s.ticks.size();) {
        const std::size_t n = std::min(piece(rng), s.ticks.size() - k);
        stripper.on_crossings(std::span<const Tick>(s.ticks).subspan(k, n), kTick_s,
                              s.first_level + static_cast<std::int64_t>(k) * s.direction, s.direction, kStep_rad);
        k += n;
      }
    }
    stripper.take(r.samples);
  }
  r.fits = std::move(log.records);
  r.fitted = stripper.windows_fitted();
  r.dropped = stripper.windows_dropped();
  return r;
}

}  // namespace

TEST(DitherStripperCrossings, AStretchAtOnceGivesWhatItsCrossingsOneByOneGive) {
  const std::vector<Stretch> stretches = make_stretches();
  const Fed one_by_one = feed(stretches, 0, 0);
  // Both dithered spans give their half cycles (less the ends and the first after the stop).
  ASSERT_GT(one_by_one.fitted, static_cast<std::uint64_t>(2 * kHalfCycles - 10));
  std::printf("%llu windows fitted, %llu dropped\n", static_cast<unsigned long long>(one_by_one.fitted), static_cast<unsigned long long>(one_by_one.dropped));
  for (const auto& [cut, seed] : {std::pair{1, 1}, {7, 2}, {300, 3}, {1 << 20, 4}}) {
    const Fed bulk = feed(stretches, cut, static_cast<std::uint64_t>(seed));
    SCOPED_TRACE(cut);
    EXPECT_EQ(bulk.fitted, one_by_one.fitted);
    EXPECT_EQ(bulk.dropped, one_by_one.dropped);
    // Each window's record, which a replay's cache matches on (the crossings received when it
    // was fitted among them): a cache written on one path is read on the other.
    ASSERT_EQ(bulk.fits.size(), one_by_one.fits.size());
    for (std::size_t i = 0; i < bulk.fits.size(); ++i) {
      ASSERT_TRUE(bulk.fits[i].same_window(one_by_one.fits[i])) << i;
      ASSERT_EQ(bulk.fits[i].c0_psi_rad, one_by_one.fits[i].c0_psi_rad) << i;
    }
    ASSERT_EQ(bulk.samples.size(), one_by_one.samples.size());
    for (std::size_t i = 0; i < bulk.samples.size(); ++i) {
      const AngleSample& a = bulk.samples[i];
      const AngleSample& b = one_by_one.samples[i];
      ASSERT_EQ(a.time_s, b.time_s) << i;
      ASSERT_EQ(a.uncompensated_rad, b.uncompensated_rad) << i;
      ASSERT_EQ(a.compensated_rad, b.compensated_rad) << i;
      ASSERT_EQ(a.after_reset, b.after_reset) << i;
    }
  }
}

TEST(DitherStripperCrossings, AWindowWithAHoleIsDroppedNotFitted) {
  // A hole in the middle of half cycle 60 (where the beat is fastest), in each window that
  // spans it: the window centred on it is judged by its widest hole (more than h/4: dropped),
  // its neighbours, which it reaches, by how close their crossings come to their ends.
  const std::vector<Stretch> stretches = make_stretches();
  const double half_s = 0.5 / kDitherHz;
  const double mid_s = 61.0 * half_s;
  const Fed whole = feed(stretches, 0, 0);
  const Fed narrow = feed(stretches, 0, 0, mid_s - 0.08 * half_s, mid_s + 0.08 * half_s);
  const Fed wide = feed(stretches, 0, 0, mid_s - 0.15 * half_s, mid_s + 0.15 * half_s);
  EXPECT_EQ(narrow.dropped, whole.dropped);  // 0.16 h: every window still fitted
  EXPECT_EQ(narrow.fitted, whole.fitted);
  EXPECT_EQ(wide.dropped, whole.dropped + 3);  // 0.3 h: its own window and both neighbours
  EXPECT_EQ(wide.fitted, whole.fitted - 3);
  // The samples left are the same windows' (their times unchanged).
  ASSERT_EQ(wide.samples.size() + 3, whole.samples.size());
  EXPECT_EQ(wide.samples.back().time_s, whole.samples.back().time_s);
}

