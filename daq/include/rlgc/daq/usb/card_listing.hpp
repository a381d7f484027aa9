// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The cards connected now (rlgc devices, --source auto): where each is, what it says it is,
// and whether this user may open it.
#include <cstdint>
#include <string>
#include <vector>

#include "rlgc/daq/usb/wire_protocol.hpp"

namespace rlgc::usb {

struct CardListing {
  std::string location;  ///< "bus 1 device 2 (1209:4c47)"
  bool accessible = false;
  std::string problem;   ///< why it could not be opened or asked (permission: names the udev rule)
  std::string serial;    ///< only readable once opened
  CardIdentity identity; ///< valid if accessible and problem is empty
};

/// Throws UsbError(io) only if libusb itself cannot start.
std::vector<CardListing> list_cards(std::uint16_t vendor_id = kDefaultVendorId,
                                    std::uint16_t product_id = kDefaultProductId);

}  // namespace rlgc::usb
