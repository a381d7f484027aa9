// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/usb/packet_decoder.hpp"

#include <algorithm>

#include <fmt/format.h>

namespace rlgc::usb {

namespace {
constexpr unsigned kChannelShift = 40;
constexpr unsigned kEdgeShift = 48;
constexpr std::uint64_t kChannelMask = 0xFF;
}  // namespace

void PacketDecoder::note_problem(const std::string& what) {
  ++stats_.bad_packets;
  if (stats_.first_problem.empty()) stats_.first_problem = what;
  gap_pending_ = true;
}

void PacketDecoder::mark_gap(Tick to_tick, EventBlock& block) {
  block.gaps.push_back({last_tick_, std::max(to_tick, last_tick_)});
  gap_pending_ = false;
}

void PacketDecoder::restart_stream(Tick gap_ticks, EventBlock& block) {
  tick_offset_ = last_tick_ + gap_ticks;
  expected_sequence_.reset();
  block.gaps.push_back({last_tick_, tick_offset_});
  gap_pending_ = false;
  last_tick_ = tick_offset_;
}

void PacketDecoder::feed(std::span<const std::uint8_t> transfer, EventBlock& block) {
  std::size_t at = 0;
  while (at < transfer.size()) {
    const std::size_t left = transfer.size() - at;
    const std::uint8_t* p = transfer.data() + at;
    if (left < kPacketHeaderBytes || !std::equal(kPacketMagic.begin(), kPacketMagic.end(), p)) {
      note_problem(fmt::format("{} bytes without a packet header at sequence {}", left,
                               expected_sequence_.value_or(0)));
      return;  // the rest of this transfer cannot be framed
    }
    PacketHeader h;
    h.sequence = static_cast<std::uint32_t>(get_le(p + 4, 4));
    h.record_count = static_cast<std::uint16_t>(get_le(p + 8, 2));
    h.flags = static_cast<std::uint16_t>(get_le(p + 10, 2));
    h.tick_high = static_cast<std::uint32_t>(get_le(p + 12, 4));
    const std::size_t bytes = kPacketHeaderBytes + kRecordBytes * h.record_count;
    if (bytes > left) {
      note_problem(fmt::format("packet {} says {} records but only {} bytes follow", h.sequence,
                               h.record_count, left - kPacketHeaderBytes));
      return;
    }
    at += bytes;
    ++stats_.packets;
    if (expected_sequence_ && h.sequence != *expected_sequence_) {
      stats_.lost_packets += static_cast<std::uint32_t>(h.sequence - *expected_sequence_);
      gap_pending_ = true;
    }
    expected_sequence_ = h.sequence + 1;
    if ((h.flags & packet_overflow) != 0) {
      ++stats_.overflows;
      gap_pending_ = true;
    }
    if ((h.flags & packet_heartbeat) != 0) ++stats_.heartbeats;
    stats_.clock_unlocked = (h.flags & packet_clock_unlocked) != 0;
    if ((h.flags & packet_last) != 0) stats_.saw_last_packet = true;

    // Ticks: the header's high bits belong to the first record; a record whose low bits go
    // backwards has crossed a 2^40 boundary.
    std::uint64_t high = h.tick_high;
    std::uint64_t prev_low = 0;
    const std::uint8_t* r = p + kPacketHeaderBytes;
    for (std::uint16_t i = 0; i < h.record_count; ++i, r += kRecordBytes) {
      const std::uint64_t rec = get_le(r, kRecordBytes);
      const std::uint64_t low = rec & kRecordTickMask;
      if (i > 0 && low < prev_low) ++high;
      prev_low = low;
      const Tick tick = tick_offset_ + ((high << kRecordTickBits) | low);
      if (tick < last_tick_) {
        note_problem(fmt::format("packet {}: tick {} goes back before {}", h.sequence, tick, last_tick_));
        continue;
      }
      if (gap_pending_) mark_gap(tick, block);
      last_tick_ = tick;
      const auto channel = static_cast<ChannelId>((rec >> kChannelShift) & kChannelMask);
      if (channel == kTimeMarkerChannel) continue;
      if (channel >= channel_count_) {
        ++stats_.unknown_channel_records;
        continue;
      }
      block.events.push_back({tick, channel, ((rec >> kEdgeShift) & 1U) != 0 ? Edge::rising : Edge::falling});
      ++stats_.events;
    }
  }
  block.complete_until_tick = std::max(block.complete_until_tick, last_tick_);
}

}  // namespace rlgc::usb
