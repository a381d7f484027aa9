// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The USB counter card as an event source (libusb). Several bulk-IN transfers stay in
// flight on a dedicated event thread; each completed transfer is copied into a fixed pool
// slot and handed to the reading thread through a lock-free single-producer queue, so a slow
// reader never stalls the USB side and memory stays bounded (a full pool drops the transfer,
// which the sequence numbers then mark as a gap). Unplug, link loss and errors end the stream
// after everything received has been delivered, with a one-line reason.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "rlgc/core/event_source.hpp"
#include "rlgc/daq/usb/packet_decoder.hpp"
#include "rlgc/daq/usb/usb_error.hpp"
#include "rlgc/daq/usb/wire_protocol.hpp"

namespace rlgc::usb {

struct UsbCardOptions {
  std::uint16_t vendor_id = kDefaultVendorId;
  std::uint16_t product_id = kDefaultProductId;
  std::string serial;            ///< empty: the first card found
  double wait_for_card_s = 0.0;  ///< wait this long for a card to be plugged in
  double reconnect_s = 0.0;      ///< after an unplug, wait this long for the same card (0: end)
  double link_timeout_s = 1.0;   ///< no packet (not even a heartbeat) for this long: link dead
  unsigned transfers_in_flight = 8;
  std::size_t handoff_slots = 256;  ///< transfers buffered between USB and the reader
  /// Empty: from the card's channel count -- gyros of (A, B, pick-off) if it divides by 3,
  /// else of (A, B).
  ChannelMap channels;
  std::vector<ChannelThreshold> thresholds;  ///< empty: the card's defaults
};

struct UsbCardStats {
  DecoderStats decoder;
  std::uint64_t transfers = 0;
  std::uint64_t host_overruns = 0;  ///< transfers dropped because the reader fell behind
  std::size_t max_handoff_depth = 0;
  std::uint64_t stalls = 0;
  std::uint64_t transfer_errors = 0;
  unsigned reconnects = 0;
};

class UsbCard final : public EventSource {
 public:
  /// Finds (waiting up to wait_for_card_s), opens, configures and starts the card.
  /// Throws UsbError: no_card, access_denied (names the udev rule), busy, protocol, io.
  explicit UsbCard(UsbCardOptions options);
  ~UsbCard() override;
  UsbCard(const UsbCard&) = delete;
  UsbCard& operator=(const UsbCard&) = delete;

  [[nodiscard]] const SourceInfo& info() const override;
  /// Blocks up to 100 ms for data: an empty block means "nothing yet", not the end.
  bool read(EventBlock& block) override;
  /// Sends STOP; read() delivers the rest up to the card's last packet, then ends.
  bool request_stop() override;

  [[nodiscard]] const CardIdentity& identity() const;
  [[nodiscard]] UsbCardStats stats() const;
  /// Why the stream ended ("" while it runs): unplugged, link dead, stopped, failed.
  [[nodiscard]] const std::string& end_reason() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace rlgc::usb
