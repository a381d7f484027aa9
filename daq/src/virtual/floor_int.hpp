// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// ⌊x⌋ as an integer, inline. The virtual gyro takes several floors per integrator step (the
// dither spline's knot, the ideal detector's quarter-turns, the card's tick), and the
// baseline x86-64 build has no rounding instruction: std::floor is a call into libm there
// (libm's floor alone was 0.9 % of the virtual gyro benchmark's samples, perf).
#include <cassert>
#include <cstdint>

namespace rlgc::sim {

/// The same value as static_cast<std::int64_t>(std::floor(x)), for |x| < 2^62 (the phases,
/// knots and ticks it serves stay far below).
inline std::int64_t floor_to_int64(double x) {
  constexpr double kLimit = 4.611686018427387904e18;  // 2^62
  assert(x > -kLimit && x < kLimit);
  (void)kLimit;
  const auto toward_zero = static_cast<std::int64_t>(x);
  return static_cast<double>(toward_zero) > x ? toward_zero - 1 : toward_zero;
}

}  // namespace rlgc::sim
