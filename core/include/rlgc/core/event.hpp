// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The event model every source shares: a counter card timestamps comparator edges with a
// free-running clock. An event is (tick, channel, edge); nothing else is measured.
#include <cstdint>
#include <vector>

namespace rlgc {

/// Card clock count. 64 bits: at 100 MHz it wraps after 5800 years.
using Tick = std::uint64_t;
using ChannelId = std::uint16_t;

enum class Edge : std::uint8_t { falling = 0, rising = 1 };

struct CrossingEvent {
  Tick tick = 0;
  ChannelId channel = 0;
  Edge edge = Edge::rising;

  friend bool operator==(const CrossingEvent&, const CrossingEvent&) = default;
};

/// The card's free-running clock: converts ticks to seconds.
struct CardClock {
  double rate_hz = 100e6;

  [[nodiscard]] double seconds(Tick t) const { return static_cast<double>(t) / rate_hz; }
  [[nodiscard]] double tick_s() const { return 1.0 / rate_hz; }
};

/// A stretch of the stream the source could not deliver (device FIFO overflow, a sequence
/// gap): whatever was between the two ticks is unknown, so decoders must resynchronise.
struct StreamGap {
  Tick from_tick = 0;
  Tick to_tick = 0;
};

}  // namespace rlgc
