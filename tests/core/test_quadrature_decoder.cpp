// SPDX-License-Identifier: GPL-3.0-or-later
#include <gtest/gtest.h>

#include <vector>

#include "rlgc/core/quadrature_decoder.hpp"

using namespace rlgc;

namespace {

struct In {
  SignalRole role;
  Edge edge;
};
constexpr In Ar{SignalRole::a, Edge::rising};
constexpr In Af{SignalRole::a, Edge::falling};
constexpr In Br{SignalRole::b, Edge::rising};
constexpr In Bf{SignalRole::b, Edge::falling};

std::vector<DecodedEdge> run(QuadratureDecoder& d, const std::vector<In>& in) {
  std::vector<DecodedEdge> out;
  for (const In& e : in) out.push_back(d.feed(e.role, e.edge));
  return out;
}

/// Edges of A = sin ψ, B = cos ψ while ψ increases through 0, π/2, π, 3π/2, 2π, ...
const std::vector<In> kForward = {Ar, Bf, Af, Br, Ar, Bf, Af, Br};

}  // namespace

TEST(QuadratureDecoder, ForwardMotionCountsQuarterFringes) {
  QuadratureDecoder d;
  const auto out = run(d, kForward);
  EXPECT_EQ(out[0].status, DecodeStatus::syncing);
  for (std::size_t i = 1; i < out.size(); ++i) {
    ASSERT_EQ(out[i].status, DecodeStatus::ok) << i;
    EXPECT_EQ(out[i].direction, +1);
    EXPECT_EQ(out[i].level - out[1].level, static_cast<std::int64_t>(i - 1));
    EXPECT_FALSE(out[i].reversal);
  }
  EXPECT_DOUBLE_EQ(d.phase_step_rad(), 3.14159265358979323846 / 2.0);
  // The B falling edge at ψ = π/2 is level 1 (mod 4).
  EXPECT_EQ(((out[1].level % 4) + 4) % 4, 1);
}

TEST(QuadratureDecoder, BackwardMotionCountsDown) {
  QuadratureDecoder d;
  const auto out = run(d, {Br, Af, Bf, Ar, Br, Af});
  for (std::size_t i = 1; i < out.size(); ++i) {
    ASSERT_EQ(out[i].status, DecodeStatus::ok);
    EXPECT_EQ(out[i].direction, -1);
    EXPECT_EQ(out[i].level - out[1].level, -static_cast<std::int64_t>(i - 1));
  }
}

TEST(QuadratureDecoder, ReversalIsTwoEdgesAtTheSameLevel) {
  QuadratureDecoder d;
  // Up through 0, π/2, π; turn around before 3π/2; back down through π, π/2 (B = cos ψ
  // rises going down through π/2); turn again and go up through π/2.
  const auto out = run(d, {Ar, Bf, Af, Ar, Br, Bf});
  EXPECT_EQ(out[2].level, out[3].level);
  EXPECT_TRUE(out[3].reversal);
  EXPECT_EQ(out[3].direction, -1);
  EXPECT_EQ(out[4].level, out[3].level - 1);
  // ... and a second turnaround right away.
  EXPECT_TRUE(out[5].reversal);
  EXPECT_EQ(out[5].direction, +1);
  EXPECT_EQ(d.reversals(), 2U);
  EXPECT_EQ(d.lost_edges(), 0U);
}

TEST(QuadratureDecoder, ChatterAtOneLevelNetsZero) {
  QuadratureDecoder d;
  // Comparator noise near a turnaround: A chatters several times at one level.
  const auto out = run(d, {Ar, Bf, Af, Ar, Af, Ar, Af, Br});
  for (std::size_t i = 2; i <= 6; ++i) EXPECT_EQ(out[i].level, out[2].level);
  EXPECT_EQ(d.reversals(), 4U);
  EXPECT_EQ(out[7].level, out[2].level + 1);  // still moving up after the chatter
  EXPECT_EQ(d.lost_edges(), 0U);
}

TEST(QuadratureDecoder, LostEdgeIsCountedAndBreaksContinuity) {
  QuadratureDecoder d;
  // After A falls at π, B must rise next (3π/2); a second B falling edge means the B rising
  // edge in between was lost.
  const auto out = run(d, {Ar, Bf, Af, Bf, Ar, Br});
  EXPECT_EQ(out[2].status, DecodeStatus::ok);
  EXPECT_EQ(out[3].status, DecodeStatus::lost_edge);
  EXPECT_EQ(d.lost_edges(), 1U);
  // Decoding resumes with the next edges; the lost edge is not mistaken for a reversal.
  EXPECT_EQ(out[4].status, DecodeStatus::ok);
  EXPECT_EQ(out[5].status, DecodeStatus::ok);
  EXPECT_FALSE(out[4].reversal);
  EXPECT_EQ(d.reversals(), 0U);
}

TEST(QuadratureDecoder, SingleChannelUsesSuppliedDirection) {
  QuadratureDecoder d(DecodeMode::single_channel);
  EXPECT_DOUBLE_EQ(d.phase_step_rad(), 3.14159265358979323846);
  // Up through 0, π, 2π (A = sin ψ: rising at 0, falling at π, rising at 2π).
  auto e0 = d.feed(SignalRole::a, Edge::rising);
  auto e1 = d.feed(SignalRole::a, Edge::falling);
  auto e2 = d.feed(SignalRole::a, Edge::rising);
  EXPECT_EQ(e0.level, 0);
  EXPECT_EQ(e1.level, 1);
  EXPECT_EQ(e2.level, 2);
  // The dither turns: back down through 2π, π.
  d.set_direction(-1);
  auto e3 = d.feed(SignalRole::a, Edge::falling);
  auto e4 = d.feed(SignalRole::a, Edge::rising);
  EXPECT_EQ(e3.level, 2);
  EXPECT_TRUE(e3.reversal);
  EXPECT_EQ(e4.level, 1);
  EXPECT_EQ(e4.direction, -1);
  // B and the pick-off are not used in this mode.
  EXPECT_EQ(d.feed(SignalRole::b, Edge::rising).status, DecodeStatus::ignored);
  EXPECT_EQ(d.feed(SignalRole::pickoff, Edge::rising).status, DecodeStatus::ignored);
  // Two rising edges in a row: one falling edge was lost.
  EXPECT_EQ(d.feed(SignalRole::a, Edge::rising).status, DecodeStatus::lost_edge);
  EXPECT_EQ(d.lost_edges(), 1U);
}

TEST(QuadratureDecoder, ResyncAfterGapForgetsState) {
  QuadratureDecoder d;
  run(d, kForward);
  d.resync();
  EXPECT_EQ(d.feed(SignalRole::a, Edge::rising).status, DecodeStatus::syncing);
  EXPECT_EQ(d.feed(SignalRole::b, Edge::falling).status, DecodeStatus::ok);
  EXPECT_EQ(d.lost_edges(), 0U);
}

namespace {

/// Edges of a phase that moves on by runs and turns around at random, with the odd edge lost
/// and pick-off edges in between: what the run scan must tell apart from plain motion.
std::vector<EdgeCode> wandering_edges(std::size_t count, unsigned seed) {
  std::vector<EdgeCode> codes;
  unsigned state = seed;
  const auto next = [&state] {
    state = state * 1664525U + 1013904223U;  // a fixed LCG: the test is the same on every run
    return state >> 8U;
  };
  int a = 1;
  int b = 1;
  bool up = true;
  while (codes.size() < count) {
    const unsigned r = next() % 1000U;
    if (r < 30) up = !up;                                  // a turnaround
    if (r >= 30 && r < 34) {                               // a pick-off edge
      codes.push_back(edge_code(SignalRole::pickoff, (r & 1U) != 0 ? Edge::rising : Edge::falling));
      continue;
    }
    const bool toggle_a = (a == b) != up;
    if (toggle_a) a = 1 - a; else b = 1 - b;
    if (r >= 34 && r < 36) continue;                       // this edge lost
    codes.push_back(toggle_a ? edge_code(SignalRole::a, a == 1 ? Edge::rising : Edge::falling)
                             : edge_code(SignalRole::b, b == 1 ? Edge::rising : Edge::falling));
  }
  return codes;
}

}  // namespace

TEST(QuadratureDecoder, RunScanTakesWhatStepWouldTakeOneByOne) {
  // From every position of a wandering sequence and for limits either side of the scan's
  // eight-byte words: the same count, the same levels and the same state as step() in a loop
  // that stops at a pick-off, as the compensator's did.
  const std::vector<EdgeCode> codes = wandering_edges(4000, 7U);
  QuadratureDecoder d;
  std::size_t compared = 0;
  std::size_t longest = 0;
  for (std::size_t i = 0; i < codes.size(); ++i) {
    QuadratureDecoder::Run at_i;
    if (d.begin_run(at_i)) {
      for (const std::size_t limit : {std::size_t{0}, std::size_t{3}, std::size_t{8}, std::size_t{13}, std::size_t{64}}) {
        const std::size_t reach = std::min(limit, codes.size() - i);
        QuadratureDecoder::Run by_step = at_i;
        std::vector<std::int64_t> levels;
        std::int64_t level = 0;
        // step() is given comparator edges only (its caller stops at a pick-off).
        while (levels.size() < reach && role_of(codes[i + levels.size()]) != SignalRole::pickoff &&
               by_step.step(role_of(codes[i + levels.size()]), edge_of(codes[i + levels.size()]), level)) {
          levels.push_back(level);
        }
        QuadratureDecoder::Run by_scan = at_i;
        const auto s = by_scan.scan(codes.data() + i, reach);
        ASSERT_EQ(s.count, levels.size()) << "at " << i << ", limit " << limit;
        for (std::size_t k = 0; k < s.count; ++k) {
          ASSERT_EQ(s.first_level + static_cast<std::int64_t>(k) * s.direction, levels[k]) << i << " " << k;
        }
        EXPECT_EQ(by_scan.a, by_step.a);
        EXPECT_EQ(by_scan.b, by_step.b);
        EXPECT_EQ(by_scan.interval, by_step.interval);
        EXPECT_EQ(by_scan.previous_level, by_step.previous_level);
        longest = std::max(longest, s.count);
        ++compared;
      }
    }
    d.feed(role_of(codes[i]), edge_of(codes[i]));
  }
  EXPECT_GT(compared, 15000U);
  EXPECT_GE(longest, 40U);  // stretches long enough for several words
}
