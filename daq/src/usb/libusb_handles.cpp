// SPDX-License-Identifier: GPL-3.0-or-later
#include "libusb_handles.hpp"

#include <array>

#include <fmt/format.h>

namespace rlgc::usb {

std::string access_denied_message(const std::string& where) {
  return fmt::format(
      "permission denied opening the counter card at {}: install the udev rules "
      "(sudo cmake --install build, or copy udev/{} to /etc/udev/rules.d/, then "
      "sudo udevadm control --reload && sudo udevadm trigger) and replug the card; "
      "or join the plugdev group",
      where, kUdevRulesFile);
}

namespace detail {

namespace {
constexpr unsigned kControlTimeout_ms = 1000;
constexpr int kInterface = 0;
}  // namespace

ContextPtr make_context() {
  libusb_context* ctx = nullptr;
  if (const int r = libusb_init(&ctx); r != 0) {
    throw UsbError(UsbErrorKind::io, fmt::format("libusb could not start: {}", libusb_strerror(r)));
  }
  return ContextPtr(ctx);
}

std::string device_location(libusb_device* dev) {
  libusb_device_descriptor d{};
  (void)libusb_get_device_descriptor(dev, &d);
  return fmt::format("bus {} device {} ({:04x}:{:04x})", libusb_get_bus_number(dev),
                     libusb_get_device_address(dev), d.idVendor, d.idProduct);
}

std::vector<libusb_device*> matching_devices(libusb_context* ctx, std::uint16_t vid, std::uint16_t pid) {
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(ctx, &list);
  std::vector<libusb_device*> out;
  for (ssize_t i = 0; i < n; ++i) {
    libusb_device_descriptor d{};
    if (libusb_get_device_descriptor(list[i], &d) == 0 && d.idVendor == vid && d.idProduct == pid) {
      out.push_back(libusb_ref_device(list[i]));
    }
  }
  if (list != nullptr) libusb_free_device_list(list, 1);
  return out;
}

void unref_all(std::vector<libusb_device*>& devices) {
  for (libusb_device* d : devices) libusb_unref_device(d);
  devices.clear();
}

OpenCard::OpenCard(libusb_device* dev) : location_(device_location(dev)) {
  if (const int r = libusb_open(dev, &handle_); r != 0) {
    handle_ = nullptr;
    if (r == LIBUSB_ERROR_ACCESS) throw UsbError(UsbErrorKind::access_denied, access_denied_message(location_));
    if (r == LIBUSB_ERROR_NO_DEVICE) throw UsbError(UsbErrorKind::no_card, fmt::format("the card at {} is gone", location_));
    throw UsbError(UsbErrorKind::io, fmt::format("cannot open the card at {}: {}", location_, libusb_strerror(r)));
  }
  (void)libusb_set_auto_detach_kernel_driver(handle_, 1);
  if (const int r = libusb_claim_interface(handle_, kInterface); r != 0) {
    libusb_close(handle_);
    handle_ = nullptr;
    if (r == LIBUSB_ERROR_BUSY) {
      throw UsbError(UsbErrorKind::busy, fmt::format("the card at {} is in use by another program", location_));
    }
    if (r == LIBUSB_ERROR_ACCESS) throw UsbError(UsbErrorKind::access_denied, access_denied_message(location_));
    if (r == LIBUSB_ERROR_NO_DEVICE) throw UsbError(UsbErrorKind::no_card, fmt::format("the card at {} is gone", location_));
    throw UsbError(UsbErrorKind::io, fmt::format("cannot claim the card at {}: {}", location_, libusb_strerror(r)));
  }
  claimed_ = true;
}

OpenCard::~OpenCard() {
  if (handle_ == nullptr) return;
  if (claimed_) (void)libusb_release_interface(handle_, kInterface);
  libusb_close(handle_);
}

std::string OpenCard::serial() const {
  libusb_device_descriptor d{};
  if (libusb_get_device_descriptor(libusb_get_device(handle_), &d) != 0 || d.iSerialNumber == 0) return {};
  std::array<unsigned char, 128> buf{};
  const int n = libusb_get_string_descriptor_ascii(handle_, d.iSerialNumber, buf.data(), static_cast<int>(buf.size()));
  if (n <= 0) return {};
  return {reinterpret_cast<const char*>(buf.data()), static_cast<std::size_t>(n)};
}

namespace {
[[noreturn]] void control_failed(const std::string& location, Request r, int code) {
  const std::string name = request_name(static_cast<std::uint8_t>(r));
  if (code == LIBUSB_ERROR_PIPE) {
    throw UsbError(UsbErrorKind::protocol, fmt::format("the card at {} refused {} (STALL)", location, name));
  }
  if (code == LIBUSB_ERROR_NO_DEVICE) {
    throw UsbError(UsbErrorKind::no_card, fmt::format("the card at {} went away during {}", location, name));
  }
  if (code == LIBUSB_ERROR_TIMEOUT) {
    throw UsbError(UsbErrorKind::io, fmt::format("the card at {} did not answer {} within {} ms", location, name,
                                                 kControlTimeout_ms));
  }
  throw UsbError(UsbErrorKind::io, fmt::format("{} to the card at {} failed: {}", name, location, libusb_strerror(code)));
}
}  // namespace

int OpenCard::control_in(Request r, std::span<std::uint8_t> data) const {
  const int n = libusb_control_transfer(handle_, kRequestTypeIn, static_cast<std::uint8_t>(r), 0, kInterface,
                                        data.data(), static_cast<std::uint16_t>(data.size()), kControlTimeout_ms);
  if (n < 0) control_failed(location_, r, n);
  return n;
}

void OpenCard::control_out(Request r, std::span<const std::uint8_t> data) const {
  // libusb takes a non-const buffer for both directions; an OUT transfer only reads it.
  const int n = libusb_control_transfer(handle_, kRequestTypeOut, static_cast<std::uint8_t>(r), 0, kInterface,
                                        const_cast<std::uint8_t*>(data.data()),
                                        static_cast<std::uint16_t>(data.size()), kControlTimeout_ms);
  if (n < 0) control_failed(location_, r, n);
}

CardIdentity OpenCard::identity() const {
  std::array<std::uint8_t, kIdentityBytes> b{};
  const int n = control_in(Request::get_identity, b);
  try {
    return decode_identity(std::span<const std::uint8_t>(b.data(), static_cast<std::size_t>(n)));
  } catch (const std::runtime_error& e) {
    throw UsbError(UsbErrorKind::protocol, fmt::format("the card at {}: {}", location_, e.what()));
  }
}

CardStatus OpenCard::status() const {
  std::array<std::uint8_t, kStatusBytes> b{};
  const int n = control_in(Request::get_status, b);
  try {
    return decode_status(std::span<const std::uint8_t>(b.data(), static_cast<std::size_t>(n)));
  } catch (const std::runtime_error& e) {
    throw UsbError(UsbErrorKind::protocol, fmt::format("the card at {}: {}", location_, e.what()));
  }
}

void OpenCard::configure(const CardConfig& config) const { control_out(Request::set_config, encode_config(config)); }

void OpenCard::start() const { control_out(Request::start, {}); }

bool OpenCard::stop() const noexcept {
  const int n = libusb_control_transfer(handle_, kRequestTypeOut, static_cast<std::uint8_t>(Request::stop), 0,
                                        kInterface, nullptr, 0, kControlTimeout_ms);
  return n >= 0;
}

}  // namespace detail
}  // namespace rlgc::usb
