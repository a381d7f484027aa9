// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The counter card's USB wire protocol, version 1 (docs/usb-protocol.md): the constants, the
// identity/config/status structures of the control requests and the bulk stream's packet
// layout. Pure byte encoding -- no libusb here -- so the host backend, the device emulator
// in tests/ and the fuzzer share one definition.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "rlgc/core/defaults.hpp"
#include "rlgc/core/event.hpp"

namespace rlgc::usb {

inline constexpr std::uint16_t kDefaultVendorId = defaults::kUsbVendorId;
inline constexpr std::uint16_t kDefaultProductId = defaults::kUsbProductId;
inline constexpr std::uint8_t kInterfaceClass = 0xFF;       // vendor specific
inline constexpr std::uint8_t kInterfaceSubclass = 0x52;    // 'R'
inline constexpr std::uint8_t kInterfaceProtocol = 0x01;
inline constexpr std::uint8_t kBulkInEndpoint = 0x81;
inline constexpr std::uint16_t kProtocolVersion = 1;
/// The rules file that grants access (udev/); named in every permission error.
inline constexpr std::string_view kUdevRulesFile = "70-rlgc-counter-card.rules";

/// bmRequestType of the vendor requests: vendor type, interface recipient.
inline constexpr std::uint8_t kRequestTypeOut = 0x41;
inline constexpr std::uint8_t kRequestTypeIn = 0xC1;

enum class Request : std::uint8_t {
  get_identity = 0x01,
  set_config = 0x02,
  start = 0x03,
  stop = 0x04,
  get_status = 0x05,
};
/// "GET_IDENTITY" etc.; "request 0x.." for one this version does not define.
std::string request_name(std::uint8_t request);

// ---- GET_IDENTITY -------------------------------------------------------------------------
inline constexpr std::size_t kIdentityBytes = 64;
inline constexpr unsigned kMinTimestampBits = 40;
inline constexpr std::size_t kRecordBytes = 8;

struct CardIdentity {
  std::uint16_t protocol_version = kProtocolVersion;
  std::uint16_t firmware_version = 0x0100;  ///< major·256 + minor
  double clock_hz = 100e6;
  std::uint16_t channel_count = 3;
  std::uint8_t timestamp_bits = 40;
  std::uint8_t record_bytes = kRecordBytes;
  std::uint32_t max_records_per_packet = 8190;  ///< 16 + 8·8190 bytes = 64 KiB

  [[nodiscard]] std::string firmware_string() const;  ///< "1.0"
};
std::array<std::uint8_t, kIdentityBytes> encode_identity(const CardIdentity& id);
/// Throws std::runtime_error naming the field if the card's answer is short or unusable.
CardIdentity decode_identity(std::span<const std::uint8_t> bytes);

// ---- SET_CONFIG ---------------------------------------------------------------------------
/// v1 carries 32-bit masks: two edge bits per channel, so at most 16 channels.
inline constexpr unsigned kMaxConfigChannels = 16;

struct ChannelThreshold {
  std::int16_t threshold_mV = 0;
  std::uint16_t hysteresis_mV = 20;
  friend bool operator==(const ChannelThreshold&, const ChannelThreshold&) = default;
};

struct CardConfig {
  std::uint32_t channel_mask = 0;  ///< bit c: channel c enabled
  std::uint32_t edge_mask = 0;     ///< bit 2c: rising on c, bit 2c+1: falling on c
  std::vector<ChannelThreshold> thresholds;  ///< one per channel of the card

  /// Every one of `channels` channels enabled on both edges, default thresholds.
  static CardConfig all_edges(unsigned channels);
  friend bool operator==(const CardConfig&, const CardConfig&) = default;
};
std::vector<std::uint8_t> encode_config(const CardConfig& config);
/// Throws std::runtime_error if the payload does not hold a whole configuration.
CardConfig decode_config(std::span<const std::uint8_t> bytes);

// ---- GET_STATUS ---------------------------------------------------------------------------
inline constexpr std::size_t kStatusBytes = 16;
enum StatusFlag : std::uint32_t {
  status_running = 1U << 0U,
  status_fifo_overflowed = 1U << 1U,
  status_clock_unlocked = 1U << 2U,
};
struct CardStatus {
  std::uint32_t flags = 0;
  std::uint32_t fifo_fill_records = 0;
  Tick tick_now = 0;
};
std::array<std::uint8_t, kStatusBytes> encode_status(const CardStatus& status);
CardStatus decode_status(std::span<const std::uint8_t> bytes);

// ---- Bulk IN stream -----------------------------------------------------------------------
inline constexpr std::array<std::uint8_t, 4> kPacketMagic = {0x52, 0x4C, 0x47, 0x50};  // "RLGP"
inline constexpr std::size_t kPacketHeaderBytes = 16;
inline constexpr unsigned kRecordTickBits = 40;
inline constexpr std::uint64_t kRecordTickMask = (std::uint64_t{1} << kRecordTickBits) - 1;
/// Channel 255 is not an input: a time marker record carries the card's tick when it closed
/// the packet (every packet ends with one; a heartbeat is a packet with only that).
inline constexpr ChannelId kTimeMarkerChannel = 0xFF;

enum PacketFlag : std::uint16_t {
  packet_overflow = 1U << 0U,        ///< the device FIFO overflowed before this packet: data lost
  packet_heartbeat = 1U << 1U,       ///< nothing but the time marker: link alive, gyro idle
  packet_clock_unlocked = 1U << 2U,  ///< the card's clock reference is not locked
  packet_last = 1U << 3U,            ///< the last packet after STOP
};

struct PacketHeader {
  std::uint32_t sequence = 0;  ///< +1 per packet since START
  std::uint16_t record_count = 0;
  std::uint16_t flags = 0;
  std::uint32_t tick_high = 0;  ///< bits 40..71 of the tick of the packet's first record
};

/// One record: bits 0-39 tick (low bits), 40-47 channel, 48 edge (1 rising).
std::uint64_t encode_record(Tick tick, ChannelId channel, Edge edge);

/// Builds packets as the card's firmware does: records in tick order, closed by a time
/// marker. Used by the device emulator and to make test vectors.
class PacketWriter {
 public:
  /// Appends one packet (header + records + time marker at `close_tick`) to `out`.
  /// `events` must be in tick order, all at or before `close_tick`, and fewer than the
  /// record count field holds.
  static void append(std::vector<std::uint8_t>& out, std::uint32_t sequence, std::uint16_t flags,
                     std::span<const CrossingEvent> events, Tick close_tick);
};

/// Byte helpers shared by the encoders (little-endian, as the wire).
void put_le(std::uint8_t* p, std::uint64_t v, std::size_t bytes);
std::uint64_t get_le(const std::uint8_t* p, std::size_t bytes);

}  // namespace rlgc::usb
