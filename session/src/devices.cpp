// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/session/devices.hpp"

#include "rlgc/daq/sigrok/sigrok_source.hpp"
#include "rlgc/daq/usb/card_listing.hpp"
#include "rlgc/daq/usb/usb_error.hpp"
#include "rlgc/session/session_error.hpp"

namespace rlgc::session {

std::vector<DeviceListing> list_devices(const UsbOptions& usb) {
  std::vector<usb::CardListing> cards;
  try {
    cards = usb::list_cards(usb.vendor_id, usb.product_id);
  } catch (const usb::UsbError& e) {
    throw SessionError(ErrorKind::source, e.what());
  }
  std::vector<DeviceListing> out;
  for (const usb::CardListing& c : cards) {
    DeviceListing d;
    d.kind = "usb";
    d.location = c.location;
    d.accessible = c.accessible;
    d.problem = c.problem;
    if (c.problem.empty()) {
      d.serial = c.serial;
      d.source = c.serial.empty() ? "usb" : "usb:" + c.serial;
      d.firmware = c.identity.firmware_string();
      d.clock_hz = c.identity.clock_hz;
      d.channels = c.identity.channel_count;
      d.timestamp_bits = c.identity.timestamp_bits;
    }
    out.push_back(std::move(d));
  }
  return out;
}

std::vector<DeviceListing> list_sigrok_devices() {
  std::vector<DeviceListing> out;
  for (const sigrok::SigrokDeviceListing& l : sigrok::list_sigrok_devices()) {
    DeviceListing d;
    d.kind = "sigrok";
    d.location = l.description;
    d.source = l.spec;
    d.accessible = true;
    d.channels = static_cast<unsigned>(l.channels.size());
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace rlgc::session
