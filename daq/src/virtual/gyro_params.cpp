// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/daq/virtual/gyro_params.hpp"

#include <cmath>

#include <fmt/format.h>

namespace rlgc::sim {
namespace {
constexpr int kMaxLockinHarmonicOrder = 8;
/// A dither more than this fraction off its nominal frequency is another gyro.
constexpr double kMaxDitherDetune = 0.2;
/// A warm-up moves a resonance by a fraction of a percent (a flexure's stiffness changes by
/// 1e-4 to 1e-3 per kelvin); the bound keeps the truth's cycles (counted at the starting
/// frequency) within 1e-2 of the gyro's.
constexpr double kMaxDitherWarmup = 0.01;
/// Third-harmonic distortion beyond this is no longer a dither a compensator should expect.
constexpr double kMaxDitherDistortion = 0.2;
}  // namespace

std::string validate(const GyroParams& p) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!positive(p.perimeter_m)) return fmt::format("length must be > 0 m (got {})", p.perimeter_m);
  if (!positive(p.wavelength_m)) return fmt::format("wavelength must be > 0 m (got {})", p.wavelength_m);
  if (!non_negative(p.lockin_deg_per_s)) {
    return fmt::format("lockin must be >= 0 deg/s (got {})", p.lockin_deg_per_s);
  }
  if (!std::isfinite(p.beta_rad)) return "beta must be finite";
  if (!positive(p.dither_freq_hz)) {
    return fmt::format("dither-freq must be > 0 Hz (got {})", p.dither_freq_hz);
  }
  if (!positive(p.dither_amp_deg_per_s)) {
    return fmt::format("dither-amp must be > 0 deg/s (got {})", p.dither_amp_deg_per_s);
  }
  if (p.dither_amp_deg_per_s <= p.lockin_deg_per_s) {
    return fmt::format("dither-amp ({} deg/s) must exceed the lock-in rate ({} deg/s)",
                       p.dither_amp_deg_per_s, p.lockin_deg_per_s);
  }
  // Control amplitudes carry noise/0.69 truncated at 4σ: beyond 0.15 one could reach zero.
  if (!(non_negative(p.dither_noise) && p.dither_noise <= 0.15)) {
    return fmt::format("dither-noise must be in [0, 0.15] (got {})", p.dither_noise);
  }
  const double input_deg_per_s = rad_per_s_to_deg_per_s(p.input_rate_rad_per_s());
  if (!std::isfinite(input_deg_per_s) || std::abs(input_deg_per_s) >= 0.5 * p.dither_amp_deg_per_s) {
    return fmt::format("input-rate ({:g} deg/h = {:g} deg/s) must stay below half the dither amplitude "
                       "({:g} deg/s = {:g} deg/h here), or the dither never turns the phase around",
                       rad_per_s_to_deg_per_h(p.input_rate_rad_per_s()), input_deg_per_s,
                       0.5 * p.dither_amp_deg_per_s, 0.5 * p.dither_amp_deg_per_s * kSecondsPerHour);
  }
  if (!(std::isfinite(p.latitude_deg) && std::abs(p.latitude_deg) <= 90.0)) {
    return fmt::format("latitude must be within [-90, 90] deg (got {})", p.latitude_deg);
  }
  if (!non_negative(p.rate_noise_deg_per_rt_h)) {
    return fmt::format("rate-noise must be >= 0 deg/rt-h (got {})", p.rate_noise_deg_per_rt_h);
  }
  if (!(non_negative(p.lockin_drift) && p.lockin_drift < 1.0)) {
    return fmt::format("lockin-drift must be in [0, 1) (got {})", p.lockin_drift);
  }
  if (!std::isfinite(p.beta_drift_rad_per_s)) return "beta-drift must be finite";
  if (!positive(p.drift_period_s)) {
    return fmt::format("drift-period must be > 0 s (got {})", p.drift_period_s);
  }
  for (const LockinHarmonic& h : p.lockin_harmonics) {
    if (h.order < 2 || h.order > kMaxLockinHarmonicOrder) {
      return fmt::format("lock-in harmonic order must be 2..{} (got {})", kMaxLockinHarmonicOrder, h.order);
    }
    if (!(non_negative(h.relative) && h.relative < 1.0)) {
      return fmt::format("lock-in harmonic {} amplitude must be in [0, 1) of Ω_L (got {})", h.order, h.relative);
    }
    if (!std::isfinite(h.phase_rad)) return fmt::format("lock-in harmonic {} phase must be finite", h.order);
  }
  if (!non_negative(p.lockin_walk_per_rt_s)) {
    return fmt::format("lockin-walk must be >= 0 per rt-s (got {})", p.lockin_walk_per_rt_s);
  }
  if (!non_negative(p.beta_walk_rad_per_rt_s)) {
    return fmt::format("beta-walk must be >= 0 rad/rt-s (got {})", p.beta_walk_rad_per_rt_s);
  }
  if (!(std::isfinite(p.lockin_warmup) && p.lockin_warmup > -1.0)) {
    return fmt::format("lockin-warmup must be > -1 (a fraction of Ω_L; got {})", p.lockin_warmup);
  }
  if (!std::isfinite(p.beta_warmup_rad)) return "beta-warmup must be finite";
  if (!positive(p.warmup_time_s)) return fmt::format("warmup-time must be > 0 s (got {})", p.warmup_time_s);
  if (!(std::isfinite(p.dither_detune_hz) && std::abs(p.dither_detune_hz) < kMaxDitherDetune * p.dither_freq_hz)) {
    return fmt::format("dither-detune must be within ±{:.0f} % of the dither frequency (got {} Hz)",
                       100.0 * kMaxDitherDetune, p.dither_detune_hz);
  }
  if (!(std::isfinite(p.dither_warmup_hz) && std::abs(p.dither_warmup_hz) < kMaxDitherWarmup * p.dither_freq_hz)) {
    return fmt::format("dither-warmup must be within ±{} % of the dither frequency (got {} Hz)",
                       100.0 * kMaxDitherWarmup, p.dither_warmup_hz);
  }
  // sin x + d·sin 3x = sin x·(1 + 3d − 4d·sin²x) keeps one zero per half cycle for d in (−1/3, 1).
  if (!(std::isfinite(p.dither_distortion) && std::abs(p.dither_distortion) <= kMaxDitherDistortion)) {
    return fmt::format("dither-distortion must be within ±{} (got {})", kMaxDitherDistortion, p.dither_distortion);
  }
  const DetectorParams& d = p.detector;
  if (!(std::isfinite(d.offset_a) && std::abs(d.offset_a) < 1.0)) {
    return fmt::format("offset-a must be within (-1, 1) of the amplitude (got {})", d.offset_a);
  }
  if (!(std::isfinite(d.offset_b) && std::abs(d.offset_b) < 1.0)) {
    return fmt::format("offset-b must be within (-1, 1) of the amplitude (got {})", d.offset_b);
  }
  if (!(std::isfinite(d.quadrature_error_rad) && std::abs(d.quadrature_error_rad) < kPi / 4.0)) {
    return fmt::format("quad-error must be within ±π/4 rad (got {})", d.quadrature_error_rad);
  }
  if (!non_negative(d.noise_rms)) {
    return fmt::format("detector-noise must be >= 0 (got {})", d.noise_rms);
  }
  if (!positive(d.noise_bandwidth_hz)) {
    return fmt::format("noise-bandwidth must be > 0 Hz (got {})", d.noise_bandwidth_hz);
  }
  if (!(non_negative(d.hysteresis) && d.hysteresis + std::max(std::abs(d.offset_a), std::abs(d.offset_b)) < 1.0)) {
    return fmt::format("hysteresis plus offset must stay below the amplitude (got {})", d.hysteresis);
  }
  if (!positive(p.integrator.max_phase_step_rad) || !positive(p.integrator.max_time_step_s)) {
    return "integrator steps must be > 0";
  }
  return {};
}

}  // namespace rlgc::sim
