// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/usb/card_listing.hpp"

#include "libusb_handles.hpp"

namespace rlgc::usb {

std::vector<CardListing> list_cards(std::uint16_t vendor_id, std::uint16_t product_id) {
  detail::ContextPtr ctx = detail::make_context();
  std::vector<libusb_device*> devices = detail::matching_devices(ctx.get(), vendor_id, product_id);
  std::vector<CardListing> out;
  for (libusb_device* dev : devices) {
    CardListing c;
    c.location = detail::device_location(dev);
    try {
      detail::OpenCard card(dev);
      c.accessible = true;
      c.serial = card.serial();
      c.identity = card.identity();
    } catch (const UsbError& e) {
      c.accessible = e.kind() != UsbErrorKind::access_denied && e.kind() != UsbErrorKind::busy;
      c.problem = e.what();
    }
    out.push_back(std::move(c));
  }
  detail::unref_all(devices);
  return out;
}

}  // namespace rlgc::usb
