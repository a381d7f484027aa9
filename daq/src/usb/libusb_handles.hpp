// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// RAII for libusb's context, device list and handle, and the card-level operations every
// user of the card shares (find, open, identity, vendor requests). Private to daq/.
#include <libusb-1.0/libusb.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "rlgc/daq/usb/usb_error.hpp"
#include "rlgc/daq/usb/wire_protocol.hpp"

namespace rlgc::usb::detail {

struct ContextDeleter {
  void operator()(libusb_context* c) const { libusb_exit(c); }
};
using ContextPtr = std::unique_ptr<libusb_context, ContextDeleter>;
ContextPtr make_context();

/// "bus 1 device 2 (1209:4c47)"
std::string device_location(libusb_device* dev);

/// The devices with the card's ids, each referenced (unref with libusb_unref_device).
std::vector<libusb_device*> matching_devices(libusb_context* ctx, std::uint16_t vid, std::uint16_t pid);
void unref_all(std::vector<libusb_device*>& devices);

/// An open card: the handle with its interface claimed.
class OpenCard {
 public:
  /// Throws UsbError (access_denied names the udev rule; busy: another program has it).
  explicit OpenCard(libusb_device* dev);
  ~OpenCard();
  OpenCard(const OpenCard&) = delete;
  OpenCard& operator=(const OpenCard&) = delete;

  [[nodiscard]] libusb_device_handle* handle() const { return handle_; }
  [[nodiscard]] const std::string& location() const { return location_; }
  [[nodiscard]] std::string serial() const;  ///< iSerialNumber; "" if the card has none
  [[nodiscard]] CardIdentity identity() const;
  [[nodiscard]] CardStatus status() const;
  void configure(const CardConfig& config) const;
  void start() const;
  /// STOP, tolerating a card that is already gone (returns false then).
  bool stop() const noexcept;

 private:
  int control_in(Request r, std::span<std::uint8_t> data) const;
  void control_out(Request r, std::span<const std::uint8_t> data) const;

  libusb_device_handle* handle_ = nullptr;
  std::string location_;
  bool claimed_ = false;
};

}  // namespace rlgc::usb::detail
