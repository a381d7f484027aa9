// SPDX-License-Identifier: GPL-3.0-or-later
// The chatter filter: runs of crossings at one level collapse by their parity.
#include <gtest/gtest.h>

#include <vector>

#include "rlgc/core/compensator/chatter_filter.hpp"

using namespace rlgc;

namespace {

struct Out {
  Crossing c;
  bool reversal;
};

struct Fed {
  std::vector<Out> out;
  std::uint64_t folded = 0;
};

/// Feeds (time, level) pairs and flushes.
Fed feed(const std::vector<Crossing>& in) {
  ChatterFilter f;
  Fed r;
  auto take = [&r, &f](int released) {
    for (int i = 0; i < released; ++i) r.out.push_back({f.released(i), i == 1});
  };
  for (const Crossing& c : in) take(f.feed(c));
  take(f.flush());
  r.folded = f.folded();
  return r;
}

}  // namespace

TEST(ChatterFilter, CleanCrossingsAndACleanTurnaroundPassUnchanged) {
  // Up through levels 1, 2, 3, turning between 3 and 4 (3 twice), down through 2, 1.
  const std::vector<Crossing> in = {{1.0, 1}, {2.0, 2}, {3.0, 3}, {3.5, 3}, {4.0, 2}, {5.0, 1}};
  const Fed r = feed(in);
  ASSERT_EQ(r.out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(r.out[i].c.time_s, in[i].time_s);
    EXPECT_EQ(r.out[i].c.level, in[i].level);
    EXPECT_EQ(r.out[i].reversal, i == 3);
  }
  EXPECT_EQ(r.folded, 0U);
}

TEST(ChatterFilter, AnOddRunIsOneCrossingAtItsMidpoint) {
  // Level 2 toggled five times around t = 2.0 on the way up.
  const Fed r = feed({{1.0, 1}, {1.9, 2}, {1.95, 2}, {2.0, 2}, {2.02, 2}, {2.1, 2}, {3.0, 3}});
  ASSERT_EQ(r.out.size(), 3U);
  EXPECT_EQ(r.out[1].c.level, 2);
  EXPECT_DOUBLE_EQ(r.out[1].c.time_s, 2.0);
  EXPECT_FALSE(r.out[1].reversal);
  EXPECT_EQ(r.folded, 4U);
}

TEST(ChatterFilter, AnEvenRunIsTheTurnaroundsPairSplitAtItsLongestQuietInterval) {
  // Up across 3 with chatter (3.0, 3.1, 3.2), the vertex beyond it, back across 3 with chatter
  // (4.0, 4.1, 4.2): six toggles at level 3, the longest quiet interval 3.2 → 4.0.
  const Fed r = feed({{2.0, 2}, {3.0, 3}, {3.1, 3}, {3.2, 3}, {4.0, 3}, {4.1, 3}, {4.2, 3}, {5.0, 2}});
  ASSERT_EQ(r.out.size(), 4U);
  EXPECT_DOUBLE_EQ(r.out[1].c.time_s, 3.1);
  EXPECT_DOUBLE_EQ(r.out[2].c.time_s, 4.1);
  EXPECT_EQ(r.out[1].c.level, 3);
  EXPECT_EQ(r.out[2].c.level, 3);
  EXPECT_FALSE(r.out[1].reversal);
  EXPECT_TRUE(r.out[2].reversal);  // the turnaround is still seen, once
  EXPECT_EQ(r.folded, 4U);
}

TEST(ChatterFilter, ResetDropsTheHeldRun) {
  ChatterFilter f;
  EXPECT_EQ(f.feed({1.0, 1}), 0);
  EXPECT_EQ(f.feed({1.1, 1}), 0);
  f.reset();
  EXPECT_EQ(f.feed({2.0, 7}), 0);  // nothing held to release
  ASSERT_EQ(f.flush(), 1);
  EXPECT_EQ(f.released(0).level, 7);
  EXPECT_EQ(f.released(0).time_s, 2.0);
}
