// SPDX-License-Identifier: GPL-3.0-or-later
// The edge angle's normal equations from carrier moments: every sum the fit reads equals the
// sum taken directly over the rows, run by run; and the stripper built on them recovers the
// dither-free angle, and the compensated one, of a dither whose crossings are exact.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "rlgc/core/compensator/carrier_moments.hpp"
#include "rlgc/core/compensator/dither_stripper.hpp"

using namespace rlgc;

namespace {

constexpr double kOmega_rad_per_s = 2.0 * M_PI * 400.0;

struct Row {
  double x, s, c, psi;
};

double carrier_at(const Row& r, Carrier f) {
  switch (f) {
    case Carrier::one: return 1.0;
    case Carrier::sin1: return r.s;
    case Carrier::cos1: return r.c;
    case Carrier::sin3: return std::sin(3.0 * std::atan2(r.s, r.c));
  }
  return 0.0;
}

int max_power(Carrier f) {
  switch (f) {
    case Carrier::one: return CarrierMoments::kMaxOnePower;
    case Carrier::sin1: return CarrierMoments::kMaxSinPower;
    case Carrier::cos1: return CarrierMoments::kMaxCosPower;
    case Carrier::sin3: return CarrierMoments::kMaxSin3Power;
  }
  return 0;
}

constexpr std::array<Carrier, 4> kCarriers = {Carrier::one, Carrier::sin1, Carrier::cos1, Carrier::sin3};

/// Every sum the fit can ask of `sums`, against the same sums over `rows` directly.
void expect_sums_match(const CarrierMoments::Sums& sums, const std::vector<Row>& rows) {
  const double scale = static_cast<double>(rows.size());
  constexpr double kRelative = 1e-13;
  for (Carrier f : kCarriers) {
    for (int p = 0; p <= max_power(f); ++p) {
      double single = 0.0;
      double with_psi = 0.0;
      for (const Row& r : rows) {
        single += std::pow(r.x, p) * carrier_at(r, f);
        with_psi += std::pow(r.x, p) * carrier_at(r, f) * r.psi;
      }
      EXPECT_NEAR(CarrierMoments::single(sums, f, p), single, kRelative * scale) << static_cast<int>(f) << " x^" << p;
      EXPECT_NEAR(CarrierMoments::with_psi(sums, f, p), with_psi, kRelative * scale * 10.0)
          << static_cast<int>(f) << " x^" << p << " psi";
      for (Carrier g : kCarriers) {
        for (int q = 0; q <= max_power(g); ++q) {
          double direct = 0.0;
          for (const Row& r : rows) direct += std::pow(r.x, p + q) * carrier_at(r, f) * carrier_at(r, g);
          EXPECT_NEAR(CarrierMoments::product(sums, f, p, g, q), direct, kRelative * scale)
              << static_cast<int>(f) << " x^" << p << " by " << static_cast<int>(g) << " x^" << q;
        }
      }
    }
  }
}

}  // namespace

TEST(CarrierMoments, EverySumEqualsTheDirectSumRunByRun) {
  // Three runs of 70, 130 and 7 rows: full blocks, partial ones, a run shorter than a block.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> x_dist(-1.0, 1.0);
  std::uniform_real_distribution<double> psi_dist(-40.0, 40.0);
  const std::array<std::size_t, 3> lengths = {70, 130, 7};
  CarrierMoments moments;
  std::vector<Row> all;
  for (std::size_t length : lengths) {
    std::vector<Row> run;
    for (std::size_t i = 0; i < length; ++i) {
      const double x = x_dist(rng);
      const double u_s = x * 0.5 / 400.0;
      const Row r{x, std::sin(kOmega_rad_per_s * u_s), std::cos(kOmega_rad_per_s * u_s), psi_dist(rng)};
      moments.add(r.x, r.s, r.c, r.psi);
      run.push_back(r);
      all.push_back(r);
    }
    const CarrierMoments::Sums sums = moments.end_run();
    EXPECT_EQ(CarrierMoments::single(sums, Carrier::one, 0), static_cast<double>(length));
    expect_sums_match(sums, run);
  }
  expect_sums_match(moments.total(), all);
  moments.reset();
  EXPECT_EQ(CarrierMoments::single(moments.total(), Carrier::one, 0), 0.0);
}

namespace {

/// ψ(t) of a gyro turning at kInputRate with a dither whose amplitude breathes and carries a
/// third harmonic, and a lock-in phase step at every turnaround.
constexpr double kDitherHz = 400.0;
constexpr double kInputRate_rad_per_s = 30.0;
constexpr double kAmplitude_rad = 120.0;
constexpr double kPhaseStep_rad = M_PI / 2.0;  // the quadrature decoder's level spacing
constexpr int kHalfCycles = 60;

double dither_rad(double t_s) {
  const double breathing = 1.0 + 0.02 * std::sin(2.0 * M_PI * 5.0 * t_s);
  const double wt = kOmega_rad_per_s * t_s;
  return kAmplitude_rad * breathing * (std::sin(wt) + 0.01 * std::sin(3.0 * wt));
}

}  // namespace

class DitherStripperExact : public ::testing::TestWithParam<int> {};

TEST_P(DitherStripperExact, RecoversTheAngleAndTheCompensatedAngleOfExactCrossings) {
  // The parameter: turnarounds before the dither's frequency counts as measured (the meter's
  // first intervals), whose half cycles wait for it and are fitted with it afterwards.
  const int unmeasured = GetParam();
  // Turnarounds at the dither's extremes (k + ½)·π/ω; the step δ_k lands there, S_k is the
  // sum applied through turnaround k. Crossings of every level multiple of kPhaseStep, their
  // times exact (a fine scan, then bisection), none rounded.
  std::mt19937_64 rng(11);
  std::normal_distribution<double> step_dist(0.0, 0.02);
  const double half_s = 0.5 / kDitherHz;
  std::vector<double> turn_s;
  std::vector<double> applied_rad;
  double sum = 0.0;
  for (int k = 0; k <= kHalfCycles; ++k) {
    turn_s.push_back((k + 0.5) * half_s);
    sum += step_dist(rng);
    applied_rad.push_back(sum);
  }
  DitherStripper stripper(0);
  std::vector<AngleSample> samples;
  constexpr int kScanSteps = 4000;  // per half cycle; a level crossed twice within one is missed
  for (int k = 0; k < kHalfCycles; ++k) {
    const double level_offset = applied_rad[static_cast<std::size_t>(k)];
    const auto psi = [&](double t) { return kInputRate_rad_per_s * t + dither_rad(t) + level_offset; };
    stripper.on_turnaround(turn_s[static_cast<std::size_t>(k)], level_offset, k < unmeasured ? 0.0 : kDitherHz);
    const double a = turn_s[static_cast<std::size_t>(k)];
    const double b = turn_s[static_cast<std::size_t>(k) + 1];
    double t0 = a;
    double v0 = psi(t0);
    for (int i = 1; i <= kScanSteps; ++i) {
      const double t1 = a + (b - a) * i / kScanSteps;
      const double v1 = psi(t1);
      const double lo = std::min(v0, v1);
      const double hi = std::max(v0, v1);
      for (double level = std::ceil(lo / kPhaseStep_rad) * kPhaseStep_rad; level < hi; level += kPhaseStep_rad) {
        double ta = t0;
        double tb = t1;
        for (int it = 0; it < 60; ++it) {
          const double tm = 0.5 * (ta + tb);
          if ((psi(tm) - level) * (v0 - level) > 0.0) {
            ta = tm;
          } else {
            tb = tm;
          }
        }
        stripper.on_crossing(0.5 * (ta + tb), level);
      }
      t0 = t1;
      v0 = v1;
    }
    stripper.take(samples);
  }
  // The first window reaches back before the first turnaround, where no crossing was made;
  // the last waits for crossings after the last one: every other is fitted.
  EXPECT_EQ(stripper.windows_dropped(), 1U);
  EXPECT_EQ(samples.size(), static_cast<std::size_t>(kHalfCycles - 2));
  double worst_rad = 0.0;
  for (const AngleSample& s : samples) {
    // The sample sits at a dither zero, k·π/ω; between turnarounds k−1 and k the level is S_(k−1).
    const double k = std::round(s.time_s / half_s);
    EXPECT_NEAR(s.time_s, k * half_s, 2e-9) << s.time_s;
    const double input_rad = kInputRate_rad_per_s * s.time_s;
    EXPECT_NEAR(s.compensated_rad, input_rad, 1e-8) << s.time_s;
    EXPECT_NEAR(s.uncompensated_rad, input_rad + applied_rad[static_cast<std::size_t>(k) - 1], 1e-8) << s.time_s;
    worst_rad = std::max(worst_rad, std::abs(s.compensated_rad - input_rad));
  }
  std::printf("worst compensated error %.3g rad over %zu samples\n", worst_rad, samples.size());
}

INSTANTIATE_TEST_SUITE_P(Cases, DitherStripperExact, ::testing::Values(0, 10));
