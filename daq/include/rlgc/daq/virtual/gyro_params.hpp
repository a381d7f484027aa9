// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Parameters of one virtual gyro: the paper's model (methods.md §1) plus a detector.
// Defaults are the paper's Fig. 9 case: 28 cm triangle, Ω_L = 0.05 deg/s, 400 Hz dither at
// 100 deg/s peak rate with 5 % per-cycle amplitude noise, earth rate at 37° as input.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rlgc/core/defaults.hpp"
#include "rlgc/core/theory.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc::sim {

/// The quadrature photodiodes and their comparators. Amplitudes are normalised to 1.
struct DetectorParams {
  double offset_a = 0.0;              ///< comparator offset on A, fraction of amplitude
  double offset_b = 0.0;              ///< comparator offset on B, fraction of amplitude
  double quadrature_error_rad = 0.0;  ///< B = cos(ψ + error) instead of cos ψ
  double noise_rms = 0.0;             ///< white noise on each signal, fraction of amplitude
  double noise_bandwidth_hz = 5e6;    ///< noise is held for 1/bandwidth between samples
  double hysteresis = 0.0;            ///< comparator switches at ±hysteresis (fraction)
  /// false: only A is wired (the paper's single-channel readout of sin ψ zero crossings).
  bool quadrature = true;

  [[nodiscard]] bool noisy() const { return noise_rms > 0.0; }
};

/// Step control of the phase integrator (docs/virtual-gyro.md).
struct IntegratorSettings {
  double max_phase_step_rad = 2.0;  ///< largest change of ψ in one step
  double max_time_step_s = 4e-6;          ///< largest step near a turnaround

  /// A much finer integration of the same model, for accuracy checks.
  [[nodiscard]] IntegratorSettings refined(double factor) const {
    return {max_phase_step_rad / factor, max_time_step_s / factor};
  }
};

/// One harmonic of the lock-in term: Ω_L·h·sin(n·ψ + β_n) besides the fundamental
/// Ω_L·sin(ψ + β) (intensity coupling between the beams makes the beat non-sinusoidal).
struct LockinHarmonic {
  int order = 2;             ///< n ≥ 2
  double relative = 0.0;     ///< h_n, fraction of Ω_L
  double phase_rad = 0.0;    ///< β_n at t = 0 (drifts with β)
};

struct GyroParams {
  CavityShape shape = defaults::kShape;
  double perimeter_m = defaults::kPerimeter_m;
  double wavelength_m = kHeNeWavelength_m;
  double lockin_deg_per_s = defaults::kLockin_deg_per_s;
  double beta_rad = 0.0;
  double dither_freq_hz = defaults::kDitherFreq_hz;
  double dither_amp_deg_per_s = defaults::kDitherPeakRate_deg_per_s;  ///< mean peak dither rate
  double dither_noise = defaults::kDitherNoise;  ///< per-cycle amplitude RMS, fraction of the mean
  /// Input rate; nullopt = vertical earth rate at latitude_deg.
  std::optional<double> input_rate_deg_per_h;
  double latitude_deg = defaults::kLatitude_deg;
  double rate_noise_deg_per_rt_h = 0.0;  ///< white rate noise (quantum limit ≈ 1e-4, eq. 3)
  /// Slow drift with temperature: Ω_L·(1 + lockin_drift·sin(2πt/drift_period_s)),
  /// β + beta_drift_rad_per_s·t.
  double lockin_drift = 0.0;
  double beta_drift_rad_per_s = 0.0;
  double drift_period_s = 600.0;
  /// Harmonics of the lock-in term (docs/virtual-gyro.md).
  std::vector<LockinHarmonic> lockin_harmonics;
  /// Random walks of the lock-in constants: Ω_L·(1 + W_L(t)), β + W_β(t), Gaussian increments
  /// on knots every kDriftKnot_s, linear between them.
  double lockin_walk_per_rt_s = 0.0;    ///< RMS of W_L after 1 s (fraction of Ω_L)
  double beta_walk_rad_per_rt_s = 0.0;  ///< RMS of W_β after 1 s (rad)
  /// Warm-up: Ω_L·(1 + lockin_warmup·(1 − e^(−t/τ))), β + beta_warmup_rad·(1 − e^(−t/τ)),
  /// τ = warmup_time_s (the initial speed is warmup/τ).
  double lockin_warmup = 0.0;
  double beta_warmup_rad = 0.0;
  double warmup_time_s = 5.0;
  /// The dither runs at dither_freq_hz + dither_detune_hz while the compensator is told the
  /// nominal dither_freq_hz (a real dither's resonance is not its data sheet's).
  double dither_detune_hz = 0.0;
  /// The dither's resonance moves by this much as the gyro warms (the flexure's stiffness
  /// follows its temperature): f(t) = f_d + dither_warmup_hz·(1 − e^(−t/τ)), τ = warmup_time_s.
  /// The compensator is not told: it must follow the frequency the gyro runs at.
  double dither_warmup_hz = 0.0;
  /// Third harmonic of the dither rate: Ω_d ∝ sin ωt + distortion·sin 3ωt (a stiffening
  /// flexure); in phase, so the pick-off's zero crossings and the peak-rate samples stay put.
  double dither_distortion = 0.0;
  /// Timestamp the dither pick-off's zero crossings on a third channel (real RLG electronics
  /// provide it; the compensator strips the dither with it).
  bool pickoff = true;
  DetectorParams detector;
  IntegratorSettings integrator;

  [[nodiscard]] double k_fringes_per_rad() const {
    return scale_factor_fringes_per_rad(shape, perimeter_m, wavelength_m);
  }
  [[nodiscard]] double input_rate_rad_per_s() const {
    return input_rate_deg_per_h ? deg_per_h_to_rad_per_s(*input_rate_deg_per_h)
                                : earth_rate_vertical_rad_per_s(deg_to_rad(latitude_deg));
  }
  /// The dither's frequency at t = 0 (the truth's cycles count from it; a warm-up moves it by
  /// a fraction of a percent at most, validate()).
  [[nodiscard]] double true_dither_freq_hz() const { return dither_freq_hz + dither_detune_hz; }
  [[nodiscard]] double lockin_rad_per_s() const { return deg_per_s_to_rad_per_s(lockin_deg_per_s); }
  [[nodiscard]] double dither_amp_rad_per_s() const {
    return deg_per_s_to_rad_per_s(dither_amp_deg_per_s);
  }
};

/// Empty if the parameters describe a gyro that can be simulated, else the reason, naming
/// the offending quantity.
std::string validate(const GyroParams& p);

}  // namespace rlgc::sim
