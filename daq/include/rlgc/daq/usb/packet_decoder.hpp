// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Turns the card's bulk-IN bytes back into events: checks each packet, extends the 40-bit
// record ticks to 64 bits, and turns lost packets (sequence gaps), device FIFO overflows and
// malformed packets into marked gaps so the compensator resynchronises across them.
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "rlgc/core/event_block.hpp"
#include "rlgc/daq/usb/wire_protocol.hpp"

namespace rlgc::usb {

struct DecoderStats {
  std::uint64_t packets = 0;
  std::uint64_t heartbeats = 0;
  std::uint64_t events = 0;
  std::uint64_t lost_packets = 0;    ///< by sequence number
  std::uint64_t overflows = 0;       ///< packets flagged "device FIFO overflowed"
  std::uint64_t bad_packets = 0;     ///< wrong magic, truncated, out-of-order ticks
  std::uint64_t unknown_channel_records = 0;
  bool clock_unlocked = false;       ///< the last packet said so
  bool saw_last_packet = false;      ///< the card's final packet after STOP arrived
  std::string first_problem;         ///< what the first bad packet was, for the log
};

class PacketDecoder {
 public:
  /// `channel_count`: records on higher channels (other than the time marker) are counted
  /// and dropped.
  explicit PacketDecoder(unsigned channel_count) : channel_count_(channel_count) {}

  /// Decodes one transfer (one or more whole packets) into `block`: events, gaps and
  /// complete_until_tick. Never throws on bad bytes: they become a gap and a count.
  void feed(std::span<const std::uint8_t> transfer, EventBlock& block);

  /// A new stream after a reconnect: the card's ticks restart at 0 and its sequence at 0;
  /// they are placed after everything so far plus `gap_ticks`, and the gap is marked.
  void restart_stream(Tick gap_ticks, EventBlock& block);

  [[nodiscard]] const DecoderStats& stats() const { return stats_; }
  /// The last tick delivered (the session timeline, after any reconnect offset).
  [[nodiscard]] Tick last_tick() const { return last_tick_; }

 private:
  void note_problem(const std::string& what);
  void mark_gap(Tick to_tick, EventBlock& block);

  unsigned channel_count_;
  DecoderStats stats_;
  std::optional<std::uint32_t> expected_sequence_;
  Tick tick_offset_ = 0;   // added to the card's ticks (after a reconnect)
  Tick last_tick_ = 0;     // session timeline
  bool gap_pending_ = false;
};

}  // namespace rlgc::usb
