// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Normal draws keyed by (seed, counter): the virtual gyro's slow random processes (dither
// amplitude, lock-in drift) are pure functions of their index, so any time can be evaluated
// in any order, and how a run is cut into calls never changes them.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "rlgc/core/units.hpp"

namespace rlgc::sim::detail {

inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30U)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27U)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31U);
}

inline double unit_open(std::uint64_t bits) {  // (0, 1)
  return (static_cast<double>(bits >> 11U) + 0.5) * 0x1.0p-53;
}

/// Standard normal from a counter (Box–Muller), truncated at ±truncate_sigma.
inline double normal_from_counter(std::uint64_t seed, std::int64_t counter, double truncate_sigma) {
  const std::uint64_t h = splitmix64(seed ^ splitmix64(static_cast<std::uint64_t>(counter)));
  const double u1 = unit_open(h);
  const double u2 = unit_open(splitmix64(h));
  const double z = std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
  return std::clamp(z, -truncate_sigma, truncate_sigma);
}

}  // namespace rlgc::sim::detail
