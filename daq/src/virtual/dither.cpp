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

Dither::Dither(double freq_hz, double mean_peak_rate_rad_per_s, double amplitude_noise,
               std::uint64_t seed)
    : freq_hz_(freq_hz),
      omega_rad_per_s_(kTwoPi * freq_hz),
      inv_omega_s_(1.0 / omega_rad_per_s_),
      mean_rad_per_s_(mean_peak_rate_rad_per_s),
      noise_(amplitude_noise),
      seed_(seed) {}

double Dither::cycle_amplitude_rad_per_s(std::int64_t cycle) const {
  if (noise_ == 0.0) return mean_rad_per_s_;
  return mean_rad_per_s_ * (1.0 + noise_ * normal_from_counter(seed_, cycle));
}

const Dither::CycleAmplitudes& Dither::amplitudes(std::int64_t cycle) const {
  if (cache_.cycle != cycle) {
    const double start = cycle_amplitude_rad_per_s(cycle);
    cache_ = CycleAmplitudes{cycle, start, cycle_amplitude_rad_per_s(cycle + 1) - start};
  }
  return cache_;
}

DitherState Dither::at(double t_s) const {
  const double cycles = t_s * freq_hz_;
  // Phase from the cycle fraction keeps the argument small however long the session.
  const double wt = kTwoPi * (cycles - std::floor(cycles));
  return at(t_s, std::sin(wt), std::cos(wt));
}

double Dither::angle_at(double t_s, double c) const {
  const double cycles = t_s * freq_hz_;
  const double k = std::floor(cycles);
  const double u = cycles - k;
  const CycleAmplitudes& amps = amplitudes(static_cast<std::int64_t>(k));
  const double amp = amps.start + amps.change * u * u * (3.0 - 2.0 * u);
  return -amp * c * inv_omega_s_;
}

DitherState Dither::at(double t_s, double s, double c) const {
  const double cycles = t_s * freq_hz_;
  const double k = std::floor(cycles);
  const double u = cycles - k;
  const auto cycle = static_cast<std::int64_t>(k);
  const CycleAmplitudes& amps = amplitudes(cycle);
  const double a0 = amps.start;
  const double da = amps.change;
  // Smoothstep S(u) = 3u² − 2u³ and its derivatives in t.
  const double amp = a0 + da * u * u * (3.0 - 2.0 * u);
  const double amp_d1 = da * 6.0 * u * (1.0 - u) * freq_hz_;
  const double amp_d2 = da * (6.0 - 12.0 * u) * freq_hz_ * freq_hz_;
  const double w = omega_rad_per_s_;
  const double c_over_w = c * inv_omega_s_;
  DitherState out;
  out.angle_rad = -amp * c_over_w;
  out.rate_rad_per_s = amp * s - amp_d1 * c_over_w;
  out.accel_rad_per_s2 = amp * w * c + 2.0 * amp_d1 * s - amp_d2 * c_over_w;
  return out;
}

}  // namespace rlgc::sim
