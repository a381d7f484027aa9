// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/usb/wire_protocol.hpp"

#include <bit>
#include <stdexcept>

#include <fmt/format.h>

namespace rlgc::usb {

void put_le(std::uint8_t* p, std::uint64_t v, std::size_t bytes) {
  for (std::size_t i = 0; i < bytes; ++i) p[i] = static_cast<std::uint8_t>(v >> (8U * i));
}

std::uint64_t get_le(const std::uint8_t* p, std::size_t bytes) {
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < bytes; ++i) v |= std::uint64_t{p[i]} << (8U * i);
  return v;
}

std::string request_name(std::uint8_t request) {
  switch (static_cast<Request>(request)) {
    case Request::get_identity: return "GET_IDENTITY";
    case Request::set_config: return "SET_CONFIG";
    case Request::start: return "START";
    case Request::stop: return "STOP";
    case Request::get_status: return "GET_STATUS";
  }
  return fmt::format("request 0x{:02x}", request);
}

std::string CardIdentity::firmware_string() const {
  return fmt::format("{}.{}", firmware_version >> 8U, firmware_version & 0xFFU);
}

// Identity layout: u16 protocol, u16 firmware, u32 reserved, f64 clock, u16 channels,
// u8 timestamp bits, u8 record bytes, u32 max records per packet, zero to 64 bytes.
namespace identity_offset {
constexpr std::size_t protocol = 0, firmware = 2, clock = 8, channels = 16, ts_bits = 18,
                      record_bytes = 19, max_records = 20, used = 24;
}  // namespace identity_offset

std::array<std::uint8_t, kIdentityBytes> encode_identity(const CardIdentity& id) {
  namespace o = identity_offset;
  std::array<std::uint8_t, kIdentityBytes> b{};
  put_le(&b[o::protocol], id.protocol_version, 2);
  put_le(&b[o::firmware], id.firmware_version, 2);
  put_le(&b[o::clock], std::bit_cast<std::uint64_t>(id.clock_hz), 8);
  put_le(&b[o::channels], id.channel_count, 2);
  b[o::ts_bits] = id.timestamp_bits;
  b[o::record_bytes] = id.record_bytes;
  put_le(&b[o::max_records], id.max_records_per_packet, 4);
  return b;
}

CardIdentity decode_identity(std::span<const std::uint8_t> b) {
  namespace o = identity_offset;
  if (b.size() < o::used) {
    throw std::runtime_error(fmt::format("GET_IDENTITY answered {} bytes, expected {}", b.size(), kIdentityBytes));
  }
  CardIdentity id;
  id.protocol_version = static_cast<std::uint16_t>(get_le(&b[o::protocol], 2));
  id.firmware_version = static_cast<std::uint16_t>(get_le(&b[o::firmware], 2));
  id.clock_hz = std::bit_cast<double>(get_le(&b[o::clock], 8));
  id.channel_count = static_cast<std::uint16_t>(get_le(&b[o::channels], 2));
  id.timestamp_bits = b[o::ts_bits];
  id.record_bytes = b[o::record_bytes];
  id.max_records_per_packet = static_cast<std::uint32_t>(get_le(&b[o::max_records], 4));
  if (id.protocol_version != kProtocolVersion) {
    throw std::runtime_error(fmt::format("the card speaks protocol version {}; this rlgc knows version {}",
                                         id.protocol_version, kProtocolVersion));
  }
  if (!(id.clock_hz > 0.0) || !(id.clock_hz < 1e12)) {
    throw std::runtime_error(fmt::format("the card reports a clock of {} Hz", id.clock_hz));
  }
  if (id.channel_count == 0 || id.channel_count > kMaxConfigChannels) {
    throw std::runtime_error(fmt::format("the card reports {} channels (1 to {} in protocol v1)",
                                         id.channel_count, kMaxConfigChannels));
  }
  if (id.timestamp_bits < kMinTimestampBits || id.record_bytes != kRecordBytes) {
    throw std::runtime_error(fmt::format("the card reports {}-bit timestamps in {}-byte records; v1 needs >= {} bits in {}",
                                         id.timestamp_bits, id.record_bytes, kMinTimestampBits, kRecordBytes));
  }
  if (id.max_records_per_packet == 0 || id.max_records_per_packet > 0xFFFFU - 1U) {
    throw std::runtime_error(fmt::format("the card reports {} records per packet", id.max_records_per_packet));
  }
  return id;
}

CardConfig CardConfig::all_edges(unsigned channels) {
  CardConfig c;
  for (unsigned ch = 0; ch < channels && ch < kMaxConfigChannels; ++ch) {
    c.channel_mask |= 1U << ch;
    c.edge_mask |= 3U << (2U * ch);
  }
  c.thresholds.assign(channels, ChannelThreshold{});
  return c;
}

namespace {
constexpr std::size_t kConfigFixedBytes = 8;
constexpr std::size_t kThresholdBytes = 4;
}  // namespace

std::vector<std::uint8_t> encode_config(const CardConfig& c) {
  std::vector<std::uint8_t> b(kConfigFixedBytes + kThresholdBytes * c.thresholds.size());
  put_le(&b[0], c.channel_mask, 4);
  put_le(&b[4], c.edge_mask, 4);
  for (std::size_t i = 0; i < c.thresholds.size(); ++i) {
    std::uint8_t* p = &b[kConfigFixedBytes + kThresholdBytes * i];
    put_le(p, static_cast<std::uint16_t>(c.thresholds[i].threshold_mV), 2);
    put_le(p + 2, c.thresholds[i].hysteresis_mV, 2);
  }
  return b;
}

CardConfig decode_config(std::span<const std::uint8_t> b) {
  if (b.size() < kConfigFixedBytes || (b.size() - kConfigFixedBytes) % kThresholdBytes != 0) {
    throw std::runtime_error(fmt::format("SET_CONFIG payload of {} bytes is not 8 + 4 per channel", b.size()));
  }
  CardConfig c;
  c.channel_mask = static_cast<std::uint32_t>(get_le(&b[0], 4));
  c.edge_mask = static_cast<std::uint32_t>(get_le(&b[4], 4));
  for (std::size_t p = kConfigFixedBytes; p < b.size(); p += kThresholdBytes) {
    c.thresholds.push_back({static_cast<std::int16_t>(static_cast<std::uint16_t>(get_le(&b[p], 2))),
                            static_cast<std::uint16_t>(get_le(&b[p + 2], 2))});
  }
  return c;
}

std::array<std::uint8_t, kStatusBytes> encode_status(const CardStatus& s) {
  std::array<std::uint8_t, kStatusBytes> b{};
  put_le(&b[0], s.flags, 4);
  put_le(&b[4], s.fifo_fill_records, 4);
  put_le(&b[8], s.tick_now, 8);
  return b;
}

CardStatus decode_status(std::span<const std::uint8_t> b) {
  if (b.size() < kStatusBytes) {
    throw std::runtime_error(fmt::format("GET_STATUS answered {} bytes, expected {}", b.size(), kStatusBytes));
  }
  return {static_cast<std::uint32_t>(get_le(&b[0], 4)), static_cast<std::uint32_t>(get_le(&b[4], 4)),
          get_le(&b[8], 8)};
}

namespace {
constexpr unsigned kChannelShift = 40;
constexpr unsigned kEdgeShift = 48;
}  // namespace

std::uint64_t encode_record(Tick tick, ChannelId channel, Edge edge) {
  return (tick & kRecordTickMask) | (std::uint64_t{static_cast<std::uint8_t>(channel)} << kChannelShift) |
         (std::uint64_t{edge == Edge::rising ? 1U : 0U} << kEdgeShift);
}

void PacketWriter::append(std::vector<std::uint8_t>& out, std::uint32_t sequence, std::uint16_t flags,
                          std::span<const CrossingEvent> events, Tick close_tick) {
  const std::size_t records = events.size() + 1;  // + the time marker
  if (records > 0xFFFFU) throw std::invalid_argument("PacketWriter: too many records for one packet");
  const Tick first = events.empty() ? close_tick : events.front().tick;
  const std::size_t at = out.size();
  out.resize(at + kPacketHeaderBytes + kRecordBytes * records);
  std::uint8_t* p = out.data() + at;
  std::copy(kPacketMagic.begin(), kPacketMagic.end(), p);
  put_le(p + 4, sequence, 4);
  put_le(p + 8, records, 2);
  put_le(p + 10, flags, 2);
  put_le(p + 12, first >> kRecordTickBits, 4);
  p += kPacketHeaderBytes;
  for (const CrossingEvent& e : events) {
    put_le(p, encode_record(e.tick, e.channel, e.edge), kRecordBytes);
    p += kRecordBytes;
  }
  put_le(p, encode_record(close_tick, kTimeMarkerChannel, Edge::falling), kRecordBytes);
}

}  // namespace rlgc::usb
