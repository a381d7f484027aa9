// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What can go wrong opening or streaming from a card, each with the one line a bench
// engineer needs (the udev rule to install, the card that vanished, the request it refused).
#include <stdexcept>
#include <string>

namespace rlgc::usb {

enum class UsbErrorKind { no_card, access_denied, busy, protocol, io };

class UsbError : public std::runtime_error {
 public:
  UsbError(UsbErrorKind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  [[nodiscard]] UsbErrorKind kind() const { return kind_; }

 private:
  UsbErrorKind kind_;
};

/// The message for EACCES on a card: names the rules file and how to install it.
std::string access_denied_message(const std::string& where);

}  // namespace rlgc::usb
