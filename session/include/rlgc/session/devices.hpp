// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The acquisition devices connected now (rlgc devices, the GUI's source list): what each
// is, and whether this user may open it.
#include <string>
#include <vector>

#include "rlgc/session/session_config.hpp"

namespace rlgc::session {

struct DeviceListing {
  std::string kind;      ///< "usb", "sigrok"
  std::string location;  ///< "bus 1 device 2 (1209:4c47)"
  std::string source;    ///< what to give as the session's source ("usb:SN1234")
  bool accessible = false;
  std::string problem;   ///< why it cannot be opened ("" none); access problems name the udev rule
  std::string serial;
  std::string firmware;
  double clock_hz = 0.0;
  unsigned channels = 0;
  unsigned timestamp_bits = 0;
};

/// Throws SessionError(source) if USB itself is unavailable.
std::vector<DeviceListing> list_devices(const UsbOptions& usb);

/// The logic analyzers libsigrok finds on USB, and its demo device (kind "sigrok"; location
/// is the vendor and model, source "sigrok:DRIVER", channels their count). Never throws.
std::vector<DeviceListing> list_sigrok_devices();

}  // namespace rlgc::session
