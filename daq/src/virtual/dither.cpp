// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/virtual/dither.hpp"

#include <algorithm>
#include <cmath>

#include "rlgc/core/units.hpp"

namespace rlgc::sim {
namespace {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30U)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27U)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31U);
}

double unit_open(std::uint64_t bits) {  // (0, 1)
  return (static_cast<double>(bits >> 11U) + 0.5) * 0x1.0p-53;
}

/// Standard normal from a counter (Box–Muller), truncated so no amplitude turns negative.
double normal_from_counter(std::uint64_t seed, std::int64_t counter) {
  constexpr double kTruncateSigma = 4.0;
  const std::uint64_t h = splitmix64(seed ^ splitmix64(static_cast<std::uint64_t>(counter)));
  const double u1 = unit_open(h);
  const double u2 = unit_open(splitmix64(h));
  const double z = std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
  return std::clamp(z, -kTruncateSigma, kTruncateSigma);
}

}  // namespace

/// RMS weight of the spline at a turnaround (u = 1/4 or 3/4 of a knot interval):
/// √Σ b_i(1/4)² with b = (27, 235, 121, 1)/384. The control noise is divided by it.
constexpr double kTurnaroundWeightRms = 0.69194;

Dither::Dither(double freq_hz, double mean_peak_rate_rad_per_s, double amplitude_noise,
               std::uint64_t seed)
    : freq_hz_(freq_hz),
      omega_rad_per_s_(kTwoPi * freq_hz),
      inv_omega_s_(1.0 / omega_rad_per_s_),
      mean_rad_per_s_(mean_peak_rate_rad_per_s),
      noise_(amplitude_noise),
      seed_(seed),
      control_noise_(amplitude_noise / kTurnaroundWeightRms) {}

double Dither::cycle_amplitude_rad_per_s(std::int64_t cycle) const {
  if (noise_ == 0.0) return mean_rad_per_s_;
  return mean_rad_per_s_ * (1.0 + control_noise_ * normal_from_counter(seed_, cycle));
}

Dither::Amplitude Dither::amplitude(double t_s) const {
  // Knot j at (j + 1/4)·T; segment j spans [knot j, knot j+1).
  const double knots = t_s * freq_hz_ - 0.25;
  const double j = std::floor(knots);
  const double u = knots - j;
  const auto index = static_cast<std::int64_t>(j);
  if (cache_.index != index) {
    cache_.index = index;
    for (std::int64_t i = 0; i < 4; ++i) {
      cache_.control[static_cast<std::size_t>(i)] = cycle_amplitude_rad_per_s(index - 1 + i);
    }
  }
  const auto& p = cache_.control;
  const double u2 = u * u;
  const double u3 = u2 * u;
  const double v = 1.0 - u;
  constexpr double kSixth = 1.0 / 6.0;
  Amplitude a;
  a.value = kSixth * (v * v * v * p[0] + (3.0 * u3 - 6.0 * u2 + 4.0) * p[1] +
                      (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) * p[2] + u3 * p[3]);
  const double d1_u = 0.5 * (-v * v * p[0] + (3.0 * u2 - 4.0 * u) * p[1] +
                             (-3.0 * u2 + 2.0 * u + 1.0) * p[2] + u2 * p[3]);
  const double d2_u = v * p[0] + (3.0 * u - 2.0) * p[1] + (-3.0 * u + 1.0) * p[2] + u * p[3];
  a.d1 = d1_u * freq_hz_;
  a.d2 = d2_u * freq_hz_ * freq_hz_;
  return a;
}

DitherState Dither::at(double t_s) const {
  const double cycles = t_s * freq_hz_;
  // Phase from the cycle fraction keeps the argument small however long the session.
  const double wt = kTwoPi * (cycles - std::floor(cycles));
  return at(t_s, std::sin(wt), std::cos(wt));
}

double Dither::angle_at(double t_s, double c) const {
  return -amplitude(t_s).value * c * inv_omega_s_;
}

DitherState Dither::at(double t_s, double s, double c) const {
  const Amplitude a = amplitude(t_s);
  const double w = omega_rad_per_s_;
  const double c_over_w = c * inv_omega_s_;
  DitherState out;
  out.angle_rad = -a.value * c_over_w;
  out.rate_rad_per_s = a.value * s - a.d1 * c_over_w;
  out.accel_rad_per_s2 = a.value * w * c + 2.0 * a.d1 * s - a.d2 * c_over_w;
  return out;
}

}  // namespace rlgc::sim
