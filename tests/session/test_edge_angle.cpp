// SPDX-License-Identifier: GPL-3.0-or-later
// The dither-free angle from the edges alone (no pick-off): the same virtual gyro read both
// ways, sample by sample and in Allan deviation, and a session on a card without a pick-off.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "rlgc/core/analysis/session_summary.hpp"
#include "rlgc/core/compensator/compensator.hpp"
#include "rlgc/daq/virtual/virtual_card.hpp"
#include "rlgc/session/session.hpp"
#include "rlgc/session/session_error.hpp"

using namespace rlgc;
using namespace rlgc::sim;

namespace {

struct BothAngles {
  std::vector<AngleSample> pickoff;
  std::vector<AngleSample> edges;
  std::uint64_t dropped = 0;
  double k = 0.0;
};

/// One virtual card read by two compensators: one takes the pick-off, one the edges.
BothAngles read_both(const VirtualCardConfig& config, EstimatorKind kind = EstimatorSettings{}.kind) {
  VirtualCard card(config);
  GyroCompensatorConfig p;
  p.estimator.kind = kind;
  p.k_fringes_per_rad = config.gyros[0].k_fringes_per_rad();
  p.dither_freq_hz = config.gyros[0].dither_freq_hz;
  p.angle_source = AngleSource::pickoff;
  GyroCompensatorConfig e = p;
  e.angle_source = AngleSource::edges;
  Compensator with_pickoff(card.info().channels, card.info().clock, {p});
  Compensator with_edges(card.info().channels, card.info().clock, {e});
  BothAngles out;
  out.k = p.k_fringes_per_rad;
  EventBlock b;
  std::vector<TurnaroundRecord> turns;
  while (card.read(b)) {
    with_pickoff.process(b);
    with_edges.process(b);
    with_pickoff.take(turns, out.pickoff);
    with_edges.take(turns, out.edges);
    b.clear();
  }
  out.dropped = with_edges.gyro(0).edge_angle_dropped();
  return out;
}

struct Difference {
  std::size_t matched = 0;
  double rms_uncompensated_rad = 0.0;
  double rms_compensated_rad = 0.0;
};

/// Edge samples against the pick-off samples of the same half cycle (within 20 µs: the edge
/// fit's zero of the dither, the pick-off's zero crossing), the input angle's motion between
/// the two instants removed with the pick-off angle's local slope.
Difference compare(const BothAngles& a) {
  Difference d;
  std::size_t j = 1;
  double su = 0.0;
  double sc = 0.0;
  for (const AngleSample& e : a.edges) {
    while (j + 1 < a.pickoff.size() && a.pickoff[j].time_s < e.time_s) ++j;
    const AngleSample& lo = a.pickoff[j - 1];
    const AngleSample& hi = a.pickoff[j];
    const AngleSample& near = std::abs(lo.time_s - e.time_s) < std::abs(hi.time_s - e.time_s) ? lo : hi;
    if (std::abs(near.time_s - e.time_s) > 20e-6 || j + 1 >= a.pickoff.size()) continue;
    const double rate_unc = (a.pickoff[j + 1].uncompensated_rad - a.pickoff[j - 1].uncompensated_rad) /
                            (a.pickoff[j + 1].time_s - a.pickoff[j - 1].time_s);
    const double rate_comp = (a.pickoff[j + 1].compensated_rad - a.pickoff[j - 1].compensated_rad) /
                             (a.pickoff[j + 1].time_s - a.pickoff[j - 1].time_s);
    const double dt = e.time_s - near.time_s;
    su += std::pow(e.uncompensated_rad - near.uncompensated_rad - rate_unc * dt, 2);
    sc += std::pow(e.compensated_rad - near.compensated_rad - rate_comp * dt, 2);
    ++d.matched;
  }
  d.rms_uncompensated_rad = std::sqrt(su / static_cast<double>(d.matched));
  d.rms_compensated_rad = std::sqrt(sc / static_cast<double>(d.matched));
  return d;
}

/// Half cycles without an edge sample at the start: the fit waits for the dither's measured
/// frequency (DitherMeter), and the first and last half cycle have no full window.
constexpr std::size_t kBeforeMeasured = DitherMeter::kMinIntervals + 4;

VirtualCardConfig card(double seconds) {
  VirtualCardConfig c;
  c.duration_s = seconds;
  return c;
}

}  // namespace

TEST(EdgeAngle, MatchesThePickoffSampleBySample) {
  const BothAngles a = read_both(card(4.0));
  // One sample per half cycle, as the pick-off, once the dither's frequency is measured.
  EXPECT_GE(a.edges.size() + kBeforeMeasured, a.pickoff.size());
  EXPECT_EQ(a.dropped, 0U);
  const Difference d = compare(a);
  EXPECT_GE(d.matched + kBeforeMeasured, a.pickoff.size());
  // 5.2 mrad measured, nearly all of it the pick-off angle's own interpolation between two
  // 10 ns crossings; a fit that could not tell c₀ from the dither was off by 40-120 mrad.
  EXPECT_LT(d.rms_uncompensated_rad, 0.008);
  EXPECT_LT(d.rms_compensated_rad, 0.008);
}

TEST(EdgeAngle, FollowsADistortedDetunedDither) {
  VirtualCardConfig c = card(4.0);
  c.gyros[0].dither_distortion = 0.1;  // a third harmonic (0.49 rad off without it in the fit)
  c.gyros[0].dither_detune_hz = 15.0;  // the fit uses the measured frequency
  const BothAngles a = read_both(c);
  EXPECT_EQ(a.dropped, 0U);
  const Difference d = compare(a);
  EXPECT_GE(d.matched + kBeforeMeasured, a.pickoff.size());
  EXPECT_LT(d.rms_uncompensated_rad, 0.02);
  EXPECT_LT(d.rms_compensated_rad, 0.02);
}

TEST(EdgeAngle, FollowsADitherWhoseResonanceMovesAsItWarms) {
  // The dither's frequency moves 0.2 Hz (500 ppm) with a 1 s time constant, which the
  // compensator is not told: its measured frequency, a mean since the start, lags it by up
  // to 0.06 Hz (near 1.8 s). The edge fit's carrier follows the zeros' own spacing, so the
  // compensated angle is as clean as with a steady dither: its Allan deviation at the first
  // six τs (1.25 to 40 ms) 1.006-1.059 times the steady one's (the warm-up moves the
  // dither's phase, so the lock-in errors and the card's quantisation fall differently: 4 s
  // of them differ by that), where the carrier at the measured frequency read 4.3-5.7 times
  // it.
  VirtualCardConfig warming = card(4.0);
  warming.gyros[0].dither_warmup_hz = 0.2;
  warming.gyros[0].warmup_time_s = 1.0;
  const BothAngles steady = read_both(card(4.0));
  const BothAngles warm = read_both(warming);
  EXPECT_EQ(warm.dropped, 0U);
  EXPECT_GE(warm.edges.size() + kBeforeMeasured, warm.pickoff.size());
  const AllanResult s = allan_of_angles(steady.edges, steady.k, true, 1.0);
  const AllanResult w = allan_of_angles(warm.edges, warm.k, true, 1.0);
  ASSERT_GE(std::min(s.curve.size(), w.curve.size()), 6U);
  for (std::size_t i = 0; i < 6; ++i) {
    std::printf("tau %.4g s: warming %.4g, steady %.4g (%.3f)\n", s.curve[i].tau_s, w.curve[i].oadev,
                s.curve[i].oadev, w.curve[i].oadev / s.curve[i].oadev);
    EXPECT_LT(w.curve[i].oadev / s.curve[i].oadev, 1.15) << "tau " << s.curve[i].tau_s;
  }
}

TEST(EdgeAngle, NoHalfCycleIsLostWhileASlowOrFastDitherIsBeingMeasured) {
  // The half cycles before the dither's frequency is measured wait for it with their
  // crossings. A 100 Hz dither waits four times as long as 400 Hz, and a 300 deg/s one makes
  // three times the crossings: both had lost their first windows when the crossings kept were
  // capped at 2^16 (30 and 19 in 20 s).
  for (const auto& [freq_hz, peak_deg_per_s] : {std::pair{100.0, 100.0}, {400.0, 300.0}}) {
    SCOPED_TRACE(freq_hz);
    VirtualCardConfig c = card(1.5);
    c.gyros[0].dither_freq_hz = freq_hz;
    c.gyros[0].dither_amp_deg_per_s = peak_deg_per_s;
    const BothAngles a = read_both(c);
    EXPECT_EQ(a.dropped, 0U);
    EXPECT_GE(a.edges.size() + kBeforeMeasured, a.pickoff.size());
    const Difference d = compare(a);
    EXPECT_GE(d.matched + kBeforeMeasured, a.pickoff.size());
    // As MatchesThePickoffSampleBySample; the pick-off's interpolation error grows with the
    // beat rate at the dither's zero (14.5 mrad measured at 300 deg/s).
    EXPECT_LT(d.rms_uncompensated_rad, 0.008 * peak_deg_per_s / 100.0);
  }
}

TEST(EdgeAngle, AllanArwAgreesWithThePickoffAngle) {
  // The target: within 15 % of the pick-off angle's ARW, uncompensated and
  // compensated (measured on 100 s runs: 0.99-1.02 and 0.99-1.14; 20 s here). Compensated by
  // the joint estimator: the model's walk, ≈ 10× smaller since its ripple terms are exact near
  // the vertex, is below what 20 s of the pick-off angle's white noise lets its curve resolve
  // (the pick-off then read 0.61 of the edges).
  const BothAngles a = read_both(card(20.0), EstimatorKind::joint);
  for (const bool compensated : {false, true}) {
    const AllanResult p = allan_of_angles(a.pickoff, a.k, compensated, 1.0);
    const AllanResult e = allan_of_angles(a.edges, a.k, compensated, 1.0);
    ASSERT_TRUE(p.noise.ok && e.noise.ok);
    EXPECT_NEAR(e.noise.arw / p.noise.arw, 1.0, 0.15) << (compensated ? "compensated" : "uncompensated");
    // Beyond a few dither cycles the uncompensated curves are one; compensated, the edge
    // angle lies below: the pick-off's white angle noise (interpolation between two
    // crossings) still shows up to seconds, the fit over a period's crossings has less.
    for (std::size_t i = 0; i < std::min(p.curve.size(), e.curve.size()); ++i) {
      if (p.curve[i].tau_s < 0.3) continue;
      const double ratio = e.curve[i].oadev / p.curve[i].oadev;
      if (compensated) {
        EXPECT_LT(ratio, 1.01) << "tau " << p.curve[i].tau_s;
      } else {
        EXPECT_NEAR(ratio, 1.0, 0.01) << "tau " << p.curve[i].tau_s;
      }
    }
  }
}

TEST(EdgeAngle, ASessionWithoutAPickoffStillGivesTheAngle) {
  session::SessionConfig c;
  c.source.spec = "sim";
  c.source.pacing = session::Pacing::max;
  c.source.simulator = card(3.0);
  c.source.simulator.gyros[0].pickoff = false;
  c.duration_s = 3.0;
  c.arw_refresh_s = 0.0;
  session::Session s(c);
  const session::SessionSummary summary = s.run();
  const session::CompensationFigures& f = summary.gyros.at(0).compensations.at(0);
  EXPECT_EQ(f.angle_source, AngleSource::edges);
  EXPECT_GT(f.angle_samples, 2000U);  // 800 a second, after the model's learning
  EXPECT_GT(f.edge_angle_windows, 2300U);
  EXPECT_EQ(f.edge_angle_dropped, 0U);
  EXPECT_TRUE(f.arw_allan_rad_per_rt_s(false));
  EXPECT_EQ(f.to_json().at("angle_source"), "edges");

  // A nominal dither frequency far from the gyro's: no edge angle, and the summary names the
  // dither the turnarounds show.
  session::SessionConfig off = c;
  off.overrides.gyro.dither_freq_hz = 100.0;  // runs at 400 Hz, told 100
  const session::SessionSummary wrong = session::Session(off).run();
  const session::CompensationFigures& w = wrong.gyros.at(0).compensations.at(0);
  EXPECT_EQ(w.edge_angle_windows, 0U);
  ASSERT_TRUE(w.dither_freq_off_nominal_hz);
  EXPECT_NEAR(*w.dither_freq_off_nominal_hz, 400.0, 1.0);
  const std::vector<std::string> warnings = w.signal_warnings();
  ASSERT_EQ(warnings.size(), 1U);
  EXPECT_NE(warnings[0].find("--dither-freq 400"), std::string::npos) << warnings[0];
  EXPECT_FALSE(f.dither_freq_off_nominal_hz);
  EXPECT_TRUE(f.signal_warnings().empty());

  // Asking for the pick-off of a gyro that has none is a configuration error naming the setting.
  c.angle_source = AngleSource::pickoff;
  try {
    session::Session bad(c);
    FAIL() << "a pick-off angle without a pick-off was accepted";
  } catch (const session::SessionError& e) {
    EXPECT_EQ(e.field(), "angle-from");
  }
}
