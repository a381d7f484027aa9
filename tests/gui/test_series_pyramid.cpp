// SPDX-License-Identifier: GPL-3.0-or-later
// The decimating pyramid the plots draw from: its query equals a brute-force per-column
// min/max, a one-sample spike survives every position and zoom, chunked appends equal bulk
// appends, trimming keeps the invariants, gaps become breaks, never more than four points
// per column.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rlgc/gui/series_pyramid.hpp"

using rlgc::gui::PlotPoint;
using rlgc::gui::SeriesPyramid;

namespace {

SeriesPyramid noise(std::size_t n, std::uint32_t seed = 1, double dt = 1.0 / 800.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  SeriesPyramid p;
  double v = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    v += g(rng);
    p.append(static_cast<double>(i) * dt, v);
  }
  return p;
}

std::size_t finite_points(const std::vector<PlotPoint>& pts) {
  std::size_t n = 0;
  for (const PlotPoint& p : pts) n += std::isnan(p.v) ? 0U : 1U;
  return n;
}

}  // namespace

TEST(SeriesPyramid, QueryEqualsBruteForcePerColumnMinMax) {
  // 2^14 samples at unit spacing into 2^6 columns: 256 samples per column, so buckets never
  // straddle a column and the comparison is exact.
  constexpr std::size_t n = 1U << 14U;
  constexpr std::size_t columns = 64;
  const SeriesPyramid p = noise(n, 3, 1.0);
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> v(n);
  double x = 0.0;
  for (std::size_t i = 0; i < n; ++i) v[i] = (x += g(rng));
  const double t0 = 0.0;
  const double t1 = static_cast<double>(n);  // column c holds samples [256c, 256c+256)
  const std::vector<PlotPoint> pts = p.query(t0, t1, columns);
  for (std::size_t c = 0; c < columns; ++c) {
    double lo = 1e300, hi = -1e300;
    for (std::size_t i = c * 256; i < (c + 1) * 256; ++i) {
      lo = std::min(lo, v[i]);
      hi = std::max(hi, v[i]);
    }
    double qlo = 1e300, qhi = -1e300;
    std::size_t in_column = 0;
    for (const PlotPoint& q : pts) {
      if (q.t < static_cast<double>(c * 256) || q.t >= static_cast<double>((c + 1) * 256)) continue;
      qlo = std::min(qlo, q.v);
      qhi = std::max(qhi, q.v);
      ++in_column;
    }
    EXPECT_EQ(qlo, lo) << c;
    EXPECT_EQ(qhi, hi) << c;
    EXPECT_LE(in_column, 4U) << c;
    // first and last of the column are exact too
  }
}

TEST(SeriesPyramid, AOneSampleSpikeSurvivesEveryPositionAndZoom) {
  constexpr std::size_t n = 20000;
  for (const std::size_t at : {0UL, 1UL, 777UL, 4095UL, 4096UL, 12345UL, n - 1}) {
    SeriesPyramid p;
    for (std::size_t i = 0; i < n; ++i) p.append(static_cast<double>(i), i == at ? 1000.0 : std::sin(0.01 * static_cast<double>(i)));
    for (const std::size_t columns : {10UL, 100UL, 733UL, 1600UL, 50000UL}) {
      for (const auto& [t0, t1] : {std::pair{0.0, static_cast<double>(n)}, std::pair{static_cast<double>(at) - 500.0, static_cast<double>(at) + 500.0}}) {
        const std::vector<PlotPoint> pts = p.query(t0, t1, columns);
        bool found = false;
        for (const PlotPoint& q : pts) found = found || (q.v == 1000.0 && q.t == static_cast<double>(at));
        EXPECT_TRUE(found) << "spike at " << at << ", " << columns << " columns, [" << t0 << ", " << t1 << "]";
      }
    }
  }
}

TEST(SeriesPyramid, NeverMoreThanFourPointsPerColumn) {
  const SeriesPyramid p = noise(600 * 800);  // ten minutes at 800 samples/s
  for (const std::size_t columns : {200UL, 1200UL, 1600UL}) {
    const std::vector<PlotPoint> pts = p.query(0.0, 600.0, columns);
    EXPECT_LE(finite_points(pts), 4 * columns) << columns;
    EXPECT_GT(finite_points(pts), columns) << columns;  // and it is not empty either
  }
}

TEST(SeriesPyramid, ChunkedAppendsEqualBulkAppends) {
  const SeriesPyramid bulk = noise(100000, 9);
  SeriesPyramid chunked;
  std::mt19937 rng(9);
  std::normal_distribution<double> g(0.0, 1.0);
  double v = 0.0;
  std::size_t i = 0;
  std::mt19937 sizes(4);
  // Queries between chunks see half-built buckets; they must not disturb what follows.
  std::size_t partial_points = 0;
  while (i < 100000) {
    const std::size_t chunk = 1 + sizes() % 977;
    for (std::size_t k = 0; k < chunk && i < 100000; ++k, ++i) {
      v += g(rng);
      chunked.append(static_cast<double>(i) * (1.0 / 800.0), v);
    }
    partial_points += chunked.query(0.0, chunked.last_t(), 300).size();
  }
  EXPECT_GT(partial_points, 0U);
  for (const std::size_t columns : {50UL, 1000UL}) {
    EXPECT_EQ(bulk.query(0.0, 125.0, columns), chunked.query(0.0, 125.0, columns));
    EXPECT_EQ(bulk.query(31.1, 77.7, columns), chunked.query(31.1, 77.7, columns));
  }
}

TEST(SeriesPyramid, TrimmingKeepsTheInvariants) {
  constexpr std::size_t n = 70000;
  SeriesPyramid trimmed;
  std::vector<double> v(n);
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  double x = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    v[i] = (x += g(rng));
    trimmed.append(static_cast<double>(i), v[i]);
    if (i % 5000 == 4999) trimmed.trim_before(static_cast<double>(i) - 12345.0);
  }
  // The same as a pyramid of only the samples kept, at every zoom.
  SeriesPyramid fresh;
  const auto first = static_cast<std::size_t>(trimmed.first_t());
  for (std::size_t i = first; i < n; ++i) fresh.append(static_cast<double>(i), v[i]);
  EXPECT_EQ(trimmed.size(), fresh.size());
  EXPECT_GE(trimmed.first_t(), static_cast<double>(n - 1) - 12345.0 - 5000.0);
  for (const std::size_t columns : {7UL, 300UL, 1600UL}) {
    const auto a = trimmed.query(trimmed.first_t(), trimmed.last_t(), columns);
    const auto b = fresh.query(fresh.first_t(), fresh.last_t(), columns);
    // Extremes agree exactly (bucket boundaries may differ, the envelope may not).
    double alo = 1e300, ahi = -1e300, blo = 1e300, bhi = -1e300;
    for (const PlotPoint& p : a) { alo = std::min(alo, p.v); ahi = std::max(ahi, p.v); }
    for (const PlotPoint& p : b) { blo = std::min(blo, p.v); bhi = std::max(bhi, p.v); }
    EXPECT_EQ(alo, blo);
    EXPECT_EQ(ahi, bhi);
    EXPECT_LE(finite_points(a), 4 * columns);
  }
  // Appending after a trim still builds every level.
  for (std::size_t i = n; i < n + (1U << 16U); ++i) trimmed.append(static_cast<double>(i), 0.0);
  EXPECT_LE(finite_points(trimmed.query(trimmed.first_t(), trimmed.last_t(), 100)), 400U);
}

TEST(SeriesPyramid, GapsBecomeBreaksInTheLine) {
  SeriesPyramid p;
  for (int i = 0; i < 1000; ++i) p.append(i, 1.0);
  p.append(2000, 2.0, true);  // a reset: continuity broken here
  for (int i = 2001; i < 3000; ++i) p.append(i, 2.0);
  for (const std::size_t columns : {5UL, 100UL, 5000UL}) {
    const std::vector<PlotPoint> pts = p.query(0.0, 3000.0, columns);
    std::size_t breaks = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (!std::isnan(pts[i].v)) continue;
      ++breaks;
      EXPECT_GT(pts[i].t, 999.0) << columns;  // the break sits between the two stretches
      EXPECT_LE(pts[i].t, 2000.0) << columns;
    }
    EXPECT_EQ(breaks, 1U) << columns;
  }
  const std::vector<PlotPoint> raw = p.raw(0.0, 3000.0);
  EXPECT_EQ(std::count_if(raw.begin(), raw.end(), [](const PlotPoint& q) { return std::isnan(q.v); }), 1);
}

// Past the raw window only buckets of 16 remain: the envelope (every column's extremes) is
// still exact at every zoom, a spike still survives, breaks still break, and it costs far less.
TEST(SeriesPyramid, PastTheRawWindowTheExtremesStayExactInAFractionOfTheMemory) {
  constexpr std::size_t n = 200000;
  constexpr double window_s = 10.0;  // of 250 s at 800 samples/s
  SeriesPyramid full;
  SeriesPyramid windowed(window_s);
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  double v = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    v += g(rng);
    const double t = static_cast<double>(i) / 800.0;
    const double value = i == 54321 ? 1e4 : v;
    full.append(t, value, i == 70001);
    windowed.append(t, value, i == 70001);
  }
  EXPECT_EQ(windowed.size(), full.size());
  EXPECT_EQ(windowed.first_t(), full.first_t());
  EXPECT_EQ(windowed.last_t(), full.last_t());
  EXPECT_LT(windowed.bytes() * 2, full.bytes());  // 9 instead of 25 bytes a sample
  for (const std::size_t columns : {5UL, 300UL, 1600UL, 20000UL}) {
    // Ranges on bucket boundaries (16 samples = 0.02 s) compare exactly; see below for others.
    constexpr double e = 1e-6;
    for (const auto& [t0, t1] : {std::pair{0.0, 250.0}, std::pair{60.0, 61.0 - e}, std::pair{67.0, 68.5 - e}, std::pair{87.3, 87.6 - e}}) {
      const auto a = windowed.query(t0, t1, columns);
      const auto b = full.query(t0, t1, columns);
      const auto [alo, ahi] = windowed.value_range(t0, t1);
      const auto [blo, bhi] = full.value_range(t0, t1);
      EXPECT_EQ(alo, blo) << t0 << " " << columns;
      EXPECT_EQ(ahi, bhi) << t0 << " " << columns;
      EXPECT_LE(finite_points(a), 4 * columns + 8);
      bool spike = false;
      for (const PlotPoint& p : a) spike = spike || p.v == 1e4;
      EXPECT_EQ(spike, t0 <= 54321 / 800.0 && 54321 / 800.0 <= t1) << t0 << " " << columns;
      std::size_t breaks_a = 0, breaks_b = 0;
      for (const PlotPoint& p : a) breaks_a += std::isnan(p.v) ? 1U : 0U;
      for (const PlotPoint& p : b) breaks_b += std::isnan(p.v) ? 1U : 0U;
      EXPECT_EQ(breaks_a, breaks_b) << t0 << " " << columns;
    }
  }
  // A range that cuts buckets past the window takes those buckets whole: never less.
  const auto [clo, chi] = windowed.value_range(87.311, 87.597);
  const auto [dlo, dhi] = full.value_range(87.311, 87.597);
  EXPECT_LE(clo, dlo);
  EXPECT_GE(chi, dhi);
  // Inside the window the samples are all there, exactly.
  EXPECT_EQ(windowed.raw(245.0, 250.0), full.raw(245.0, 250.0));
  EXPECT_EQ(windowed.query(241.0, 249.0, 700), full.query(241.0, 249.0, 700));
  // Trimming reaches into the bucket-only stretch and keeps the envelope.
  windowed.trim_before(100.0);
  full.trim_before(100.0);
  EXPECT_NEAR(windowed.first_t(), 100.0, 16 / 800.0);
  EXPECT_EQ(windowed.value_range(100.02, 250.0), full.value_range(100.02, 250.0));
}
