// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The documented defaults, one place each: the seed paper's Fig. 9 gyro (28 cm triangle,
// Ω_L = 0.05 deg/s, 400 Hz dither at 100 deg/s peak rate) on a 100 MHz card, and the bench
// (latitude 37°, alignment to 1 mil). Every layer that needs one of these takes it from here:
// the virtual gyro, gyro profiles, the theory command, the session's summary.
#include <cstdint>

#include "rlgc/core/theory.hpp"

namespace rlgc::defaults {

inline constexpr CavityShape kShape = CavityShape::triangle;
inline constexpr double kPerimeter_m = 0.28;
inline constexpr double kLockin_deg_per_s = 0.05;
inline constexpr double kDitherFreq_hz = 400.0;
inline constexpr double kDitherPeakRate_deg_per_s = 100.0;
/// Per-cycle dither amplitude noise, RMS fraction of the mean peak rate.
inline constexpr double kDitherNoise = 0.05;
inline constexpr double kClock_hz = 100e6;
/// Bench latitude: the alignment figures (eqs. 1–2) and the virtual gyro's earth rate.
inline constexpr double kLatitude_deg = 37.0;
/// Heading accuracy the alignment times are computed for.
inline constexpr double kAlignmentAccuracy_mil = 1.0;
/// The counter card's USB ids (docs/usb-protocol.md): pid.codes' open-hardware range, "LG".
inline constexpr std::uint16_t kUsbVendorId = 0x1209;
inline constexpr std::uint16_t kUsbProductId = 0x4c47;

}  // namespace rlgc::defaults
