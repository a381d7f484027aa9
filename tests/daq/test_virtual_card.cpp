// SPDX-License-Identifier: GPL-3.0-or-later
// The virtual card: quantisation, merging of several gyros, jitter, determinism.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <vector>

#include "rlgc/core/quadrature_decoder.hpp"
#include "rlgc/core/units.hpp"
#include "rlgc/daq/paced_source.hpp"
#include "rlgc/daq/virtual/virtual_card.hpp"

using namespace rlgc;
using namespace rlgc::sim;

namespace {

struct Collected {
  std::vector<CrossingEvent> events;
  std::vector<TurnaroundTruth> turnarounds;
  std::size_t blocks = 0;
};

Collected collect(const VirtualCardConfig& config) {
  VirtualCard card(config);
  Collected c;
  EventBlock block;
  while (card.read(block)) {
    c.events.insert(c.events.end(), block.events.begin(), block.events.end());
    c.turnarounds.insert(c.turnarounds.end(), block.turnarounds.begin(), block.turnarounds.end());
    ++c.blocks;
  }
  return c;
}

VirtualCardConfig short_config(double duration_s = 0.2) {
  VirtualCardConfig c;
  c.duration_s = duration_s;
  return c;
}

}  // namespace

TEST(VirtualCard, SameSeedSameEventsDifferentSeedDifferent) {
  const Collected a = collect(short_config());
  const Collected b = collect(short_config());
  ASSERT_EQ(a.events, b.events);
  VirtualCardConfig other = short_config();
  other.seed = 2;
  const Collected c = collect(other);
  EXPECT_NE(a.events, c.events);
}

TEST(VirtualCard, BlockLengthDoesNotChangeTheStream) {
  VirtualCardConfig coarse = short_config();
  coarse.block_s = 0.05;
  coarse.jitter_s = 2e-9;
  VirtualCardConfig fine = coarse;
  fine.block_s = 0.0013;
  const Collected a = collect(coarse);
  const Collected b = collect(fine);
  EXPECT_GT(b.blocks, a.blocks);
  EXPECT_EQ(a.events, b.events);
}

TEST(VirtualCard, EventsAreInTickOrderAndQuantised) {
  VirtualCardConfig config = short_config();
  config.clock_hz = 20e6;
  config.jitter_s = 5e-9;
  const Collected c = collect(config);
  ASSERT_GT(c.events.size(), 50000U);
  for (std::size_t i = 1; i < c.events.size(); ++i) ASSERT_LE(c.events[i - 1].tick, c.events[i].tick);
  EXPECT_LE(c.events.back().tick, static_cast<Tick>(0.2 * 20e6));
}

TEST(VirtualCard, JitterIsGaussianWithTheGivenRms) {
  // The same edges with and without 5 ns of jitter on a 1 GHz card: the tick differences
  // are the jitter (plus the two quantisations, 1/6 tick² together): their RMS, their
  // kurtosis (3 for a Gaussian, the quantisation takes off < 0.01) and the 6σ truncation.
  constexpr double kJitter_s = 5e-9;
  VirtualCardConfig clean = short_config();
  clean.clock_hz = 1e9;
  VirtualCardConfig jittered = clean;
  jittered.jitter_s = kJitter_s;
  const Collected a = collect(clean);
  const Collected b = collect(jittered);
  ASSERT_EQ(a.events.size(), b.events.size());
  ASSERT_GT(a.events.size(), 50000U);
  double sum2 = 0.0;
  double sum4 = 0.0;
  const double sigma_ticks = kJitter_s * clean.clock_hz;
  for (std::size_t i = 0; i < a.events.size(); ++i) {
    ASSERT_EQ(a.events[i].channel, b.events[i].channel);
    const auto d = static_cast<double>(b.events[i].tick) - static_cast<double>(a.events[i].tick);
    ASSERT_LE(std::abs(d), 6.0 * sigma_ticks + 1.0);
    sum2 += d * d;
    sum4 += d * d * d * d;
  }
  const auto n = static_cast<double>(a.events.size());
  EXPECT_NEAR(std::sqrt(sum2 / n), std::sqrt(sigma_ticks * sigma_ticks + 1.0 / 6.0), 0.02 * sigma_ticks);
  const double kurtosis = (sum4 / n) / ((sum2 / n) * (sum2 / n));
  RecordProperty("kurtosis", std::to_string(kurtosis));
  EXPECT_NEAR(kurtosis, 3.0, 0.08);
}

TEST(VirtualCard, DecodedPhaseFollowsTheGyro) {
  // Decoding the card's stream must never see an impossible transition, and it sees one
  // reversal per turnaround (no detector noise, no chatter).
  const Collected c = collect(short_config(1.0));
  const ChannelMap map = ChannelMap::sequential(1, true);
  QuadratureDecoder d;
  for (const auto& e : c.events) {
    const auto s = d.feed(map.route(e.channel)->role, e.edge);
    ASSERT_NE(s.status, DecodeStatus::lost_edge);
  }
  EXPECT_EQ(d.lost_edges(), 0U);
  EXPECT_NEAR(static_cast<double>(d.reversals()), static_cast<double>(c.turnarounds.size()), 1.0);
}

TEST(VirtualCard, SeveralGyrosEachOnTheirOwnChannels) {
  VirtualCardConfig config = short_config(0.5);
  GyroParams small;
  small.perimeter_m = 0.15;
  GyroParams large;
  large.perimeter_m = 0.34;
  large.pickoff = true;
  GyroParams third;
  third.dither_freq_hz = 430.0;
  config.gyros = {small, large, third};
  VirtualCard card(config);
  const ChannelMap& map = card.info().channels;
  ASSERT_EQ(map.gyro_count(), 3U);
  std::vector<std::size_t> per_gyro(3, 0);
  std::vector<std::size_t> turns(3, 0);
  std::vector<QuadratureDecoder> decoders(3);
  EventBlock block;
  while (card.read(block)) {
    for (const auto& e : block.events) {
      const auto route = map.route(e.channel);
      ASSERT_TRUE(route);
      ++per_gyro[route->gyro];
      ASSERT_NE(decoders[route->gyro].feed(route->role, e.edge).status, DecodeStatus::lost_edge);
    }
    for (const auto& t : block.turnarounds) ++turns[t.gyro];
  }
  // Edge rate scales with K ∝ L: the 34 cm gyro sees ≈ 34/15 of the 15 cm one's edges.
  EXPECT_NEAR(static_cast<double>(per_gyro[1]) / static_cast<double>(per_gyro[0]), 0.34 / 0.15, 0.05);
  // 430 Hz dither: more turnarounds than the 400 Hz gyros.
  EXPECT_NEAR(static_cast<double>(turns[2]), 430.0, 2.0);
  EXPECT_NEAR(static_cast<double>(turns[0]), 400.0, 2.0);
}

TEST(VirtualCard, RejectsBadSettingsNamingThem) {
  VirtualCardConfig c = short_config();
  c.clock_hz = 0.0;
  EXPECT_NE(validate(c).find("clock"), std::string::npos);
  EXPECT_THROW(VirtualCard{c}, std::invalid_argument);
  c = short_config();
  c.duration_s = -1.0;
  EXPECT_NE(validate(c).find("duration"), std::string::npos);
  c = short_config();
  c.gyros.clear();
  EXPECT_FALSE(validate(c).empty());
}

// Live use: paced, a block covering card time t is not handed on before t of wall time; the
// events are the same as unpaced.
TEST(PacedSource, DeliversNoEarlierThanTheCardTime) {
  rlgc::sim::VirtualCardConfig c;
  c.duration_s = 0.3;
  rlgc::sim::VirtualCard fast(c);
  rlgc::sim::VirtualCard live_card(c);
  rlgc::PacedSource live(live_card);
  rlgc::EventBlock a;
  rlgc::EventBlock b;
  std::vector<rlgc::CrossingEvent> unpaced;
  std::vector<rlgc::CrossingEvent> paced;
  while (fast.read(a)) unpaced.insert(unpaced.end(), a.events.begin(), a.events.end());
  const auto t0 = std::chrono::steady_clock::now();
  double card_s = 0.0;
  while (live.read(b)) {
    card_s = live.info().clock.seconds(b.complete_until_tick);
    EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), card_s - 1e-3);
    paced.insert(paced.end(), b.events.begin(), b.events.end());
  }
  EXPECT_NEAR(card_s, 0.3, 1e-6);
  EXPECT_EQ(paced, unpaced);
  EXPECT_FALSE(live.request_stop());  // nothing in flight: the caller just stops reading
}
