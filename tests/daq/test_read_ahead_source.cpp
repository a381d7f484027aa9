// SPDX-License-Identifier: GPL-3.0-or-later
// The read-ahead wrapper hands on exactly the source's blocks, in order, rethrows the
// source's error where the source would have thrown it, and stops cleanly part-way.
#include <gtest/gtest.h>

#include <stdexcept>

#include "rlgc/daq/read_ahead_source.hpp"

using namespace rlgc;

namespace {

/// Blocks 0…n−1, block k holding k+1 events with ticks k·1000 + i; throws after `fail_after`.
class CountingSource final : public EventSource {
 public:
  CountingSource(int blocks, int fail_after = -1) : blocks_(blocks), fail_after_(fail_after) {}
  [[nodiscard]] const SourceInfo& info() const override { return info_; }
  bool read(EventBlock& block) override {
    block.clear();
    if (next_ == fail_after_) throw std::runtime_error("chunk 3 is damaged");
    if (next_ >= blocks_) return false;
    for (int i = 0; i <= next_; ++i) block.events.push_back(CrossingEvent{static_cast<Tick>(next_ * 1000 + i), 0, Edge::rising});
    block.complete_until_tick = static_cast<Tick>(next_ * 1000 + 999);
    ++next_;
    return true;
  }
  int reads() const { return next_; }

 private:
  SourceInfo info_;
  int blocks_;
  int fail_after_;
  int next_ = 0;
};

}  // namespace

TEST(ReadAhead, HandsOnEveryBlockInOrder) {
  CountingSource inner(200);
  ReadAheadSource ahead(inner, 3);
  EventBlock b;
  int k = 0;
  while (ahead.read(b)) {
    ASSERT_EQ(b.events.size(), static_cast<std::size_t>(k + 1));
    EXPECT_EQ(b.events.front().tick, static_cast<Tick>(k * 1000));
    EXPECT_EQ(b.events.back().tick, static_cast<Tick>(k * 1000 + k));
    EXPECT_EQ(b.complete_until_tick, static_cast<Tick>(k * 1000 + 999));
    ++k;
  }
  EXPECT_EQ(k, 200);
  EXPECT_FALSE(ahead.read(b));  // and stays ended
}

TEST(ReadAhead, RethrowsTheSourcesErrorAfterTheBlocksBeforeIt) {
  CountingSource inner(10, 3);
  ReadAheadSource ahead(inner);
  EventBlock b;
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(ahead.read(b));
  try {
    (void)ahead.read(b);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "chunk 3 is damaged");
  }
  EXPECT_FALSE(ahead.read(b));
}

TEST(ReadAhead, FinishStopsReadingAheadAndKeepsWhatWasRead) {
  CountingSource inner(1000);
  ReadAheadSource ahead(inner, 2);
  EventBlock b;
  ASSERT_TRUE(ahead.read(b));
  ahead.finish();
  const int read_by_then = inner.reads();
  EXPECT_LE(read_by_then, 1 + 2 + 1);  // the one handed on, the queue, one in flight
  int more = 0;
  while (ahead.read(b)) ++more;
  EXPECT_EQ(inner.reads(), read_by_then);  // nothing read after finish()
  EXPECT_EQ(1 + more, read_by_then);       // and nothing read was lost
}
