// SPDX-License-Identifier: GPL-3.0-or-later
// The noisy comparators against a brute-force model of the same physics: held Gaussian noise
// drawn for every noise cell, the comparator judged at each cell's sample and over the cell.
// ComparatorBank draws a uniform deviate per cell in its band and turns it into noise only
// where the noise could switch the channel; the edges it gives must have the statistics of
// drawing every cell.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "rlgc/daq/virtual/comparator_bank.hpp"

using namespace rlgc;
using namespace rlgc::sim;

namespace {

// A slow linear sweep of ψ through one of A's zeros: 100 noise cells, a fifth of them within
// 2σ of the threshold, so each sweep chatters. Through the rising zero upwards by default;
// the falling zero and the downward sweeps meet the other band and the other direction.
struct Sweep {
  double start_rad = -0.5;
  double end_rad = 0.5;
};
constexpr double kSweep_s = 20e-6;
constexpr int kTrials = 4000;

struct EdgeStats {
  double mean_count = 0.0;
  double se_count = 0.0;
  double mean_first_s = 0.0;  // time of the first edge (trials with one)
  double se_first_s = 0.0;
};

struct Accumulator {
  double n = 0, sum = 0, sum2 = 0;
  void add(double x) {
    n += 1;
    sum += x;
    sum2 += x * x;
  }
  [[nodiscard]] double mean() const { return sum / n; }
  [[nodiscard]] double se() const { return std::sqrt((sum2 / n - mean() * mean()) / (n - 1)); }
};

EdgeStats summarise(const Accumulator& count, const Accumulator& first) {
  return {count.mean(), count.se(), first.mean(), first.se()};
}

EdgeStats bank_stats(const DetectorParams& d, const Sweep& sweep) {
  Accumulator count;
  Accumulator first;
  const double rate = (sweep.end_rad - sweep.start_rad) / kSweep_s;
  for (int trial = 0; trial < kTrials; ++trial) {
    ComparatorBank bank(d, sweep.start_rad, 1000 + static_cast<std::uint64_t>(trial));
    std::vector<AnalogEdge> edges;
    bank.process(PhaseSegment(0.0, kSweep_s, sweep.start_rad, rate, sweep.end_rad, rate), edges);
    count.add(static_cast<double>(edges.size()));
    if (!edges.empty()) first.add(edges.front().time_s);
  }
  return summarise(count, first);
}

/// Every cell's noise drawn; over a cell the input moves monotonically from its value at the
/// cell's sample to its value at the cell's end, so a high comparator falls (a low one rises)
/// at the sample or inside the cell exactly when one of the two ends is past its threshold.
EdgeStats reference_stats(const DetectorParams& d, const Sweep& sweep) {
  Accumulator count;
  Accumulator first;
  const double cell_s = 1.0 / d.noise_bandwidth_hz;
  // The bank's cells are offset from t = 0 (kNoiseGridOffset_cells): the first one is cut.
  const double offset_s = (ComparatorBank::kNoiseGridOffset_cells - 1.0) * cell_s;
  const auto cells = static_cast<int>(std::ceil((kSweep_s - offset_s) / cell_s));
  std::mt19937_64 rng(99);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto input = [&](double t) {
    const double psi = sweep.start_rad + (sweep.end_rad - sweep.start_rad) * std::min(t, kSweep_s) / kSweep_s;
    return std::sin(psi) + d.offset_a;
  };
  for (int trial = 0; trial < kTrials; ++trial) {
    bool high = input(0.0) > 0.0;
    int edges = 0;
    double first_s = -1.0;
    auto flip = [&](double t) {
      high = !high;
      if (edges++ == 0) first_s = t;
    };
    for (int k = 0; k < cells; ++k) {
      const double t0 = std::max(offset_s + k * cell_s, 0.0);
      const double t1 = std::min(offset_s + (k + 1) * cell_s, kSweep_s);
      const double noise = d.noise_rms * normal(rng);
      for (const double t : {t0, t1}) {
        const double x = input(t) + noise;
        if (high ? x <= -d.hysteresis : x >= d.hysteresis) {
          // At the sample the switch is at t0; inside the cell, where the input meets the
          // threshold (linear in ψ, so solved through asin).
          double at = t0;
          if (t == t1) {
            // The input is monotonic over the cell: bisect for where it meets the threshold.
            const double level = (high ? -d.hysteresis : d.hysteresis) - noise;
            double lo = t0;
            double hi = t1;
            for (int i = 0; i < 60; ++i) {
              const double mid = 0.5 * (lo + hi);
              ((input(mid) > level) == (input(lo) > level) ? lo : hi) = mid;
            }
            at = 0.5 * (lo + hi);
          }
          flip(at);
        }
      }
    }
    count.add(edges);
    if (first_s >= 0.0) first.add(first_s);
  }
  return summarise(count, first);
}

void expect_same_statistics(const DetectorParams& d, const Sweep& sweep = {}) {
  const EdgeStats bank = bank_stats(d, sweep);
  const EdgeStats ref = reference_stats(d, sweep);
  testing::Test::RecordProperty("bank_mean_edges", std::to_string(bank.mean_count));
  testing::Test::RecordProperty("reference_mean_edges", std::to_string(ref.mean_count));
  // Four combined standard errors: the seeds are fixed, so this either holds or not.
  EXPECT_NEAR(bank.mean_count, ref.mean_count, 4.0 * std::hypot(bank.se_count, ref.se_count));
  EXPECT_NEAR(bank.mean_first_s, ref.mean_first_s, 4.0 * std::hypot(bank.se_first_s, ref.se_first_s));
  EXPECT_GT(ref.mean_count, 2.0);  // the sweep really chatters (one edge without noise)
}

}  // namespace

TEST(ComparatorBank, NoiseDrawnOnlyWhereItCanSwitchHasTheStatisticsOfEveryCellDrawn) {
  DetectorParams d;
  d.quadrature = false;
  d.noise_rms = 0.05;
  expect_same_statistics(d);
}

TEST(ComparatorBank, WithHysteresisAndOffsetTheStatisticsStillMatchEveryCellDrawn) {
  DetectorParams d;
  d.quadrature = false;
  d.noise_rms = 0.05;
  d.hysteresis = 0.04;
  d.offset_a = 0.03;
  expect_same_statistics(d);
}

TEST(ComparatorBank, NoiseWiderThanTheSignalIsDrawnInEveryCellAndMatches) {
  // A band beyond ±1 (0.2 at 8σ): the input is no longer monotonic over a band, every cell
  // is searched.
  DetectorParams d;
  d.quadrature = false;
  d.noise_rms = 0.2;
  expect_same_statistics(d);
}

TEST(ComparatorBank, TheFallingZeroAndDownwardSweepsMatchToo) {
  // The band around θ = π (A falling as ψ rises) and both bands met with ψ falling.
  DetectorParams d;
  d.quadrature = false;
  d.noise_rms = 0.05;
  d.hysteresis = 0.02;
  d.offset_a = -0.02;
  expect_same_statistics(d, Sweep{kPi - 0.5, kPi + 0.5});
  expect_same_statistics(d, Sweep{0.5, -0.5});
  expect_same_statistics(d, Sweep{kPi + 0.5, kPi - 0.5});
  // Starting inside a band, in the first period of ψ.
  expect_same_statistics(d, Sweep{0.02, kPi + 0.5});
}

TEST(ComparatorBank, ACellsNoiseDoesNotDependOnHowTheSweepIsCut) {
  // Each cell's noise is a function of (seed, channel, cell), and where the bank guesses or
  // solves a band's ends only decides how much it scans: the same ψ(t) in one segment or in
  // 37 gives the same edges (times to rounding). Both channels, hysteresis and offsets.
  DetectorParams d;
  d.noise_rms = 0.05;
  d.hysteresis = 0.02;
  d.offset_a = 0.01;
  d.offset_b = -0.02;
  const Sweep sweep{-0.5, 7.0};  // both zeros of A and of B, some twice
  const double rate = (sweep.end_rad - sweep.start_rad) / kSweep_s;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    std::vector<AnalogEdge> whole;
    ComparatorBank one(d, sweep.start_rad, seed);
    one.process(PhaseSegment(0.0, kSweep_s, sweep.start_rad, rate, sweep.end_rad, rate), whole);
    std::vector<AnalogEdge> cut;
    ComparatorBank many(d, sweep.start_rad, seed);
    constexpr int kPieces = 37;
    for (int i = 0; i < kPieces; ++i) {
      const double t0 = kSweep_s * i / kPieces;
      const double t1 = kSweep_s * (i + 1) / kPieces;
      many.process(PhaseSegment(t0, t1 - t0, sweep.start_rad + rate * t0, rate, sweep.start_rad + rate * t1, rate),
                   cut);
    }
    ASSERT_EQ(whole.size(), cut.size()) << "seed " << seed;
    ASSERT_GE(whole.size(), 5U);  // A: three zeros, B: two
    for (std::size_t i = 0; i < whole.size(); ++i) {
      EXPECT_EQ(whole[i].role, cut[i].role);
      EXPECT_EQ(whole[i].edge, cut[i].edge);
      EXPECT_NEAR(whole[i].time_s, cut[i].time_s, 1e-15);
    }
  }
}
