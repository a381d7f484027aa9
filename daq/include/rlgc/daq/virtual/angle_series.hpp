// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Trigonometry the virtual gyro's integrator needs at every step, over the bounded angles
// its step control guarantees (docs/virtual-gyro.md, Integrator).
#include <cmath>

namespace rlgc::sim {

/// sin y and cos y for the half step's advance y, which the step control keeps near 1 rad
/// (max_phase_step_rad/2). Below kSincosSeriesReach_rad: the Taylor series of sin to y¹⁹ and
/// of cos to y¹⁸ (first omitted terms < 1e-18 and < 2e-17), by Estrin's scheme; within
/// 2.2e-16 of libm's sincos over that range (2 ulp of sin, 4 of cos where it is 0.36 at
/// 1.2 rad), and ≈ 5× cheaper (libm saves and restores the rounding mode at every call).
/// Beyond it (a step control set far coarser than the default) libm's.
inline constexpr double kSincosSeriesReach_rad = 1.2;
inline void sincos_of_advance(double y, double& s, double& c) {
  if (!(std::abs(y) <= kSincosSeriesReach_rad)) {
    s = std::sin(y);
    c = std::cos(y);
    return;
  }
  constexpr double s1 = -1.0 / 6.0;
  constexpr double s2 = 1.0 / 120.0;
  constexpr double s3 = -1.0 / 5040.0;
  constexpr double s4 = 1.0 / 362880.0;
  constexpr double s5 = -1.0 / 39916800.0;
  constexpr double s6 = 1.0 / 6227020800.0;
  constexpr double s7 = -1.0 / 1307674368000.0;
  constexpr double s8 = 1.0 / 355687428096000.0;
  constexpr double s9 = -1.0 / 121645100408832000.0;
  constexpr double c1 = -0.5;
  constexpr double c2 = 1.0 / 24.0;
  constexpr double c3 = -1.0 / 720.0;
  constexpr double c4 = 1.0 / 40320.0;
  constexpr double c5 = -1.0 / 3628800.0;
  constexpr double c6 = 1.0 / 479001600.0;
  constexpr double c7 = -1.0 / 87178291200.0;
  constexpr double c8 = 1.0 / 20922789888000.0;
  constexpr double c9 = -1.0 / 6402373705728000.0;
  const double y2 = y * y;
  const double y4 = y2 * y2;
  const double y8 = y4 * y4;
  const double y16 = y8 * y8;
  const double ps = (s1 + y2 * s2) + y4 * (s3 + y2 * s4) + y8 * ((s5 + y2 * s6) + y4 * (s7 + y2 * s8)) + y16 * s9;
  const double pc =
      (c1 + y2 * c2) + y4 * (c3 + y2 * c4) + y8 * ((c5 + y2 * c6) + y4 * (c7 + y2 * c8)) + y16 * c9;
  s = y + y * y2 * ps;
  c = 1.0 + y2 * pc;
}

}  // namespace rlgc::sim
