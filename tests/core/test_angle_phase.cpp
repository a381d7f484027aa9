// SPDX-License-Identifier: GPL-3.0-or-later
// AnglePhase: the phase an Allan deviation reads, from dither-free angle samples whose two
// directions sit apart by a constant, across the resets that leave intervals out.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <vector>

#include "rlgc/core/analysis/phase_store.hpp"
#include "rlgc/core/analysis/running_figures.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc {
namespace {

constexpr double kTau_s = 1.0 / 800.0;          // pick-offs of a 400 Hz dither
constexpr double kRate_rad_per_s = 3.0;          // the beat's mean rate (Earth, bias)
constexpr double kAlternation_rad = 0.035;       // rising pick-offs +a, falling −a (hysteresis)
constexpr double kK = 1.0 / kTwoPi;              // so that the phase is in rad of ψ

/// ψ at pick-off k: the mean rate plus ±a by direction.
AngleSample sample(std::size_t k, double time_s, bool after_reset = false) {
  const double psi = kRate_rad_per_s * time_s + (k % 2 == 0 ? kAlternation_rad : -kAlternation_rad);
  return AngleSample{0, time_s, psi, psi, after_reset, 0};
}

/// The stored phase less the mean rate's part: with the directions' offsets only, it takes
/// two values, 0 and −2a/τ0 (in rate sums), whatever was left out.
std::vector<double> departures(const MemoryPhaseStore& x) {
  std::vector<double> d;
  for (std::size_t i = 0; i < x.size(); ++i) d.push_back(x.data()[i] - kRate_rad_per_s * static_cast<double>(i));
  return d;
}

void expect_two_values(const std::vector<double>& d) {
  const double low = -2.0 * kAlternation_rad / kTau_s;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const bool either = std::abs(d[i]) < 1e-6 || std::abs(d[i] - low) < 1e-6;
    ASSERT_TRUE(either) << "value " << i << " is " << d[i] << ", not 0 or " << low;
  }
}

struct PhaseRun {
  MemoryPhaseStore x;
  std::size_t parity_skips = 0;
  std::size_t intervals = 0;
};

/// 400 pick-offs; the one at `reset_at` comes after a reset, and `missing` before it never
/// came (the break swallowed them).
void run(PhaseRun& r, std::size_t reset_at, std::size_t missing = 0, double shift_s = 0.0) {
  AnglePhase phase(kK, true, r.x);
  for (std::size_t k = 0; k < 400; ++k) {
    if (k >= reset_at && k < reset_at + missing) continue;
    const bool after = k == reset_at + missing;
    phase.add(sample(k, static_cast<double>(k) * kTau_s + (k >= reset_at ? shift_s : 0.0), after));
  }
  r.parity_skips = phase.parity_skips();
  r.intervals = phase.intervals();
}

TEST(AnglePhase, AResetLeavesNoStepWhicheverDirectionItFallsOn) {
  for (const std::size_t reset_at : {100U, 101U}) {
    PhaseRun r;
    run(r, reset_at);
    expect_two_values(departures(r.x));
    // The interval across the reset is a gap of one, odd: the series resumes one sample
    // later, on the direction it left off with.
    EXPECT_EQ(r.parity_skips, 1U) << reset_at;
    EXPECT_EQ(r.intervals, 399U - 2U) << reset_at;
  }
}

TEST(AnglePhase, AGapResumesAtOnceWhenEvenAndOneSampleLaterWhenOdd) {
  // Pick-offs 200 … 202 lost: from 199 to 203 is 4 intervals, both ends of one direction, and
  // the series resumes at once; 200 and 201 lost: 3 intervals, and it skips one more. Either
  // way 4 intervals are left out.
  struct Case {
    std::size_t missing;
    std::size_t parity_skips;
  };
  for (const Case c : {Case{3, 0}, Case{2, 1}}) {
    PhaseRun r;
    run(r, 200, c.missing);
    expect_two_values(departures(r.x));
    EXPECT_EQ(r.parity_skips, c.parity_skips) << c.missing << " missing";
    EXPECT_EQ(r.intervals, 399U - 4U) << c.missing << " missing";
  }
}

TEST(AnglePhase, AGapOfNoWholeNumberOfIntervalsResumesAtOnce) {
  // The samples after the break sit half an interval off the grid: the direction cannot be
  // read from the time, so the series takes them as they come.
  PhaseRun r;
  run(r, 200, 0, 0.5 * kTau_s);
  EXPECT_EQ(r.parity_skips, 0U);
  EXPECT_EQ(r.intervals, 399U - 1U);
}

}  // namespace
}  // namespace rlgc
