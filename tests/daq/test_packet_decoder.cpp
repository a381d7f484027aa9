// SPDX-License-Identifier: GPL-3.0-or-later
// The bulk stream's packets (daq/usb/wire_protocol, packet_decoder) without USB: what the
// firmware writes is what the host reads, ticks extend across the 40-bit wrap, and every
// kind of damage becomes a counted, marked gap rather than wrong events.
#include <gtest/gtest.h>

#include "rlgc/daq/usb/packet_decoder.hpp"
#include "rlgc/daq/usb/wire_protocol.hpp"

namespace rlgc::usb {
namespace {

constexpr Tick kWrap = Tick{1} << 40U;

std::vector<CrossingEvent> ramp(Tick from, std::size_t n, Tick step, ChannelId channels = 3) {
  std::vector<CrossingEvent> v;
  for (std::size_t i = 0; i < n; ++i) {
    v.push_back({from + i * step, static_cast<ChannelId>(i % channels), i % 2 == 0 ? Edge::rising : Edge::falling});
  }
  return v;
}

TEST(WireProtocol, IdentityConfigAndStatusRoundTrip) {
  CardIdentity id;
  id.firmware_version = 0x0102;
  id.clock_hz = 20e6;
  id.channel_count = 9;
  id.max_records_per_packet = 1000;
  const auto bytes = encode_identity(id);
  const CardIdentity back = decode_identity(bytes);
  EXPECT_EQ(back.firmware_string(), "1.2");
  EXPECT_DOUBLE_EQ(back.clock_hz, 20e6);
  EXPECT_EQ(back.channel_count, 9);
  EXPECT_EQ(back.max_records_per_packet, 1000U);

  CardConfig c = CardConfig::all_edges(9);
  c.thresholds[4] = {-120, 35};
  EXPECT_EQ(decode_config(encode_config(c)), c);
  EXPECT_EQ(c.edge_mask, (1U << 18U) - 1U);

  const CardStatus s = decode_status(encode_status({status_running | status_fifo_overflowed, 17, 123456789012ULL}));
  EXPECT_EQ(s.flags, 3U);
  EXPECT_EQ(s.fifo_fill_records, 17U);
  EXPECT_EQ(s.tick_now, 123456789012ULL);
}

TEST(WireProtocol, UnusableIdentitiesAreRefusedByName) {
  CardIdentity id;
  id.protocol_version = 2;
  EXPECT_THROW(
      {
        try {
          (void)decode_identity(encode_identity(id));
        } catch (const std::runtime_error& e) {
          EXPECT_STREQ(e.what(), "the card speaks protocol version 2; this rlgc knows version 1");
          throw;
        }
      },
      std::runtime_error);
  id = {};
  id.timestamp_bits = 32;
  EXPECT_THROW((void)decode_identity(encode_identity(id)), std::runtime_error);
  id = {};
  id.clock_hz = 0.0;
  EXPECT_THROW((void)decode_identity(encode_identity(id)), std::runtime_error);
  const auto short_answer = encode_identity(CardIdentity{});
  EXPECT_THROW((void)decode_identity(std::span(short_answer.data(), 10)), std::runtime_error);
  EXPECT_EQ(request_name(0x02), "SET_CONFIG");
  EXPECT_EQ(request_name(0x7e), "request 0x7e");
}

TEST(PacketDecoder, ReadsBackWhatTheFirmwareWrote) {
  const auto events = ramp(1000, 500, 37);
  std::vector<std::uint8_t> bytes;
  PacketWriter::append(bytes, 0, 0, std::span(events).subspan(0, 200), events[199].tick);
  PacketWriter::append(bytes, 1, 0, std::span(events).subspan(200), events.back().tick + 5);
  PacketDecoder d(3);
  EventBlock b;
  d.feed(bytes, b);
  EXPECT_EQ(b.events, events);
  EXPECT_TRUE(b.gaps.empty());
  EXPECT_EQ(b.complete_until_tick, events.back().tick + 5);  // the closing time marker
  EXPECT_EQ(d.stats().packets, 2U);
  EXPECT_EQ(d.stats().events, 500U);
}

TEST(PacketDecoder, ExtendsTicksAcrossTheFortyBitWrap) {
  // A packet that starts just below 2^40 (and one far beyond: 3·2^40) crosses the wrap.
  for (const Tick base : {kWrap - 1000, 3 * kWrap - 10}) {
    const auto events = ramp(base, 100, 50);
    std::vector<std::uint8_t> bytes;
    PacketWriter::append(bytes, 0, 0, events, events.back().tick);
    PacketDecoder d(3);
    EventBlock b;
    d.feed(bytes, b);
    EXPECT_EQ(b.events, events) << base;
    EXPECT_EQ(d.stats().bad_packets, 0U);
  }
}

TEST(PacketDecoder, HeartbeatsAdvanceTimeWithoutEvents) {
  std::vector<std::uint8_t> bytes;
  PacketWriter::append(bytes, 0, packet_heartbeat, {}, 10'000'000);
  PacketWriter::append(bytes, 1, packet_heartbeat | packet_clock_unlocked, {}, 20'000'000);
  PacketDecoder d(3);
  EventBlock b;
  d.feed(bytes, b);
  EXPECT_TRUE(b.events.empty());
  EXPECT_EQ(b.complete_until_tick, 20'000'000U);
  EXPECT_EQ(d.stats().heartbeats, 2U);
  EXPECT_TRUE(d.stats().clock_unlocked);
}

TEST(PacketDecoder, LostPacketsAndOverflowsBecomeGaps) {
  const auto a = ramp(100, 10, 10);
  const auto c = ramp(10'000, 10, 10);
  const auto e = ramp(50'000, 10, 10);
  std::vector<std::uint8_t> bytes;
  PacketWriter::append(bytes, 0, 0, a, a.back().tick);
  PacketWriter::append(bytes, 3, 0, c, c.back().tick);  // 1 and 2 never arrived
  PacketWriter::append(bytes, 4, packet_overflow, e, e.back().tick);
  PacketDecoder d(3);
  EventBlock b;
  d.feed(bytes, b);
  EXPECT_EQ(d.stats().lost_packets, 2U);
  EXPECT_EQ(d.stats().overflows, 1U);
  ASSERT_EQ(b.gaps.size(), 2U);
  EXPECT_EQ(b.gaps[0].from_tick, a.back().tick);
  EXPECT_EQ(b.gaps[0].to_tick, c.front().tick);
  EXPECT_EQ(b.gaps[1].from_tick, c.back().tick);
  EXPECT_EQ(b.gaps[1].to_tick, e.front().tick);
  EXPECT_EQ(b.events.size(), 30U);
}

TEST(PacketDecoder, DamagedBytesAreCountedNotDecoded) {
  const auto a = ramp(100, 10, 10);
  std::vector<std::uint8_t> good;
  PacketWriter::append(good, 0, 0, a, a.back().tick);
  PacketDecoder d(3);
  EventBlock b;
  d.feed(good, b);

  std::vector<std::uint8_t> bad = good;  // wrong magic
  bad[0] = 'X';
  d.feed(bad, b);
  std::vector<std::uint8_t> cut(good.begin(), good.end() - 5);  // truncated
  d.feed(cut, b);
  EXPECT_EQ(d.stats().bad_packets, 2U);
  EXPECT_NE(d.stats().first_problem.find("without a packet header"), std::string::npos) << d.stats().first_problem;

  // Records from channels the card does not have are dropped and counted.
  const std::vector<CrossingEvent> odd = {{5000, 7, Edge::rising}};
  std::vector<std::uint8_t> more;
  PacketWriter::append(more, 1, 0, odd, 6000);
  const auto later = ramp(7000, 4, 10);
  PacketWriter::append(more, 2, 0, later, 8000);
  EventBlock b2;
  d.feed(more, b2);
  EXPECT_EQ(d.stats().unknown_channel_records, 1U);
  EXPECT_EQ(b2.events, later);
  ASSERT_EQ(b2.gaps.size(), 1U);  // the damaged packets before
}

TEST(PacketDecoder, ARestartedStreamContinuesTheTimeline) {
  const auto a = ramp(100, 10, 10);
  std::vector<std::uint8_t> first;
  PacketWriter::append(first, 0, 0, a, 1000);
  PacketDecoder d(3);
  EventBlock b;
  d.feed(first, b);
  d.restart_stream(5000, b);  // the card restarts at tick 0, sequence 0
  std::vector<std::uint8_t> second;
  const auto c = ramp(20, 5, 10);
  PacketWriter::append(second, 0, 0, c, 100);
  d.feed(second, b);
  ASSERT_EQ(b.gaps.size(), 1U);
  EXPECT_EQ(b.gaps[0].from_tick, 1000U);
  EXPECT_EQ(b.gaps[0].to_tick, 6000U);
  EXPECT_EQ(b.events[10].tick, 6020U);
  EXPECT_EQ(d.stats().lost_packets, 0U);
}

}  // namespace
}  // namespace rlgc::usb
