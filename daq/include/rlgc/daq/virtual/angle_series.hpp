// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Trigonometry the virtual gyro's integrator needs at every step, over the bounded angles
// its step control guarantees (docs/virtual-gyro.md, Integrator).
#include <array>
#include <cmath>

namespace rlgc::sim {

/// The Taylor coefficients of sin x = x·Σ kSinTaylor[k]·x^2k and cos x = Σ kCosTaylor[k]·x^2k:
/// (−1)^k/(2k+1)! and (−1)^k/(2k)!.
inline constexpr std::array<double, 10> kSinTaylor = {
    1.0,          -1.0 / 6.0,           1.0 / 120.0,           -1.0 / 5040.0,           1.0 / 362880.0,
    -1.0 / 39916800.0, 1.0 / 6227020800.0, -1.0 / 1307674368000.0, 1.0 / 355687428096000.0,
    -1.0 / 121645100408832000.0};
inline constexpr std::array<double, 10> kCosTaylor = {
    1.0,          -0.5,                1.0 / 24.0,           -1.0 / 720.0,           1.0 / 40320.0,
    -1.0 / 3628800.0, 1.0 / 479001600.0, -1.0 / 87178291200.0, 1.0 / 20922789888000.0,
    -1.0 / 6402373705728000.0};

/// Below this |x| sin_near_zero serves: its series' first omitted term, x¹⁵/15!, is below
/// 4e-16 there.
inline constexpr double kSinNearZeroReach_rad = 0.6;

/// sin x for |x| ≤ kSinNearZeroReach_rad: the Taylor series to x¹³ by Estrin's scheme (its
/// pairs side by side, half the dependent chain of Horner's). The detector's input is
/// evaluated at every noise cell's end inside a band, and this is a third of libm's cost.
inline double sin_near_zero(double x) {
  const auto& k = kSinTaylor;
  const double x2 = x * x;
  const double x4 = x2 * x2;
  const double x8 = x4 * x4;
  const double p = (k[1] + x2 * k[2]) + x4 * (k[3] + x2 * k[4]) + x8 * (k[5] + x2 * k[6]);
  return x + x * x2 * p;
}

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
  const auto& ks = kSinTaylor;
  const auto& kc = kCosTaylor;
  const double y2 = y * y;
  const double y4 = y2 * y2;
  const double y8 = y4 * y4;
  const double y16 = y8 * y8;
  const double ps = (ks[1] + y2 * ks[2]) + y4 * (ks[3] + y2 * ks[4]) +
                    y8 * ((ks[5] + y2 * ks[6]) + y4 * (ks[7] + y2 * ks[8])) + y16 * ks[9];
  const double pc = (kc[1] + y2 * kc[2]) + y4 * (kc[3] + y2 * kc[4]) +
                    y8 * ((kc[5] + y2 * kc[6]) + y4 * (kc[7] + y2 * kc[8])) + y16 * kc[9];
  s = y + y * y2 * ps;
  c = 1.0 + y2 * pc;
}

}  // namespace rlgc::sim
