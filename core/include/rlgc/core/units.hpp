// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Physical constants and unit conversions. Every quantity in rlgc carries its unit in its
// name (rad, s, deg_per_s, deg_per_rt_h, ...); these are the only places the factors live.
#include <numbers>

namespace rlgc {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;

inline constexpr double kSpeedOfLight_m_per_s = 299'792'458.0;
inline constexpr double kHeNeWavelength_m = 632.8e-9;
inline constexpr double kEarthRate_rad_per_s = 7.292115e-5;
inline constexpr double kSecondsPerHour = 3600.0;
inline constexpr double kArcsecPerRad = 180.0 / kPi * 3600.0;
/// One NATO mil: 1/6400 of a turn (the paper's alignment accuracy).
inline constexpr double kMil_rad = kTwoPi / 6400.0;

constexpr double deg_to_rad(double deg) { return deg * kPi / 180.0; }
constexpr double rad_to_deg(double rad) { return rad * 180.0 / kPi; }

constexpr double deg_per_s_to_rad_per_s(double v) { return deg_to_rad(v); }
constexpr double rad_per_s_to_deg_per_s(double v) { return rad_to_deg(v); }
constexpr double deg_per_h_to_rad_per_s(double v) { return deg_to_rad(v) / kSecondsPerHour; }
constexpr double rad_per_s_to_deg_per_h(double v) { return rad_to_deg(v) * kSecondsPerHour; }

/// Angle random walk: rad/√s ↔ deg/√h (√3600 = 60).
inline constexpr double kRootSecondsPerRootHour = 60.0;
constexpr double rad_per_rt_s_to_deg_per_rt_h(double v) {
  return rad_to_deg(v) * kRootSecondsPerRootHour;
}
constexpr double deg_per_rt_h_to_rad_per_rt_s(double v) {
  return deg_to_rad(v) / kRootSecondsPerRootHour;
}

}  // namespace rlgc
