// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/calib/gyro_profile.hpp"

#include <cmath>

#include <fmt/format.h>

#include "rlgc/core/defaults.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc::calib {

std::optional<KSource> parse_k_source(std::string_view name) {
  if (name == "geometry") return KSource::geometry;
  if (name == "calibration") return KSource::calibration;
  if (name == "datasheet") return KSource::datasheet;
  return std::nullopt;
}

std::string_view to_string(KSource source) {
  switch (source) {
    case KSource::geometry: return "geometry";
    case KSource::calibration: return "calibration";
    case KSource::datasheet: return "datasheet";
  }
  return "?";
}

CavityShape GyroProfile::effective_shape() const { return gyro.shape.value_or(defaults::kShape); }

double GyroProfile::effective_perimeter_m() const { return gyro.perimeter_m.value_or(defaults::kPerimeter_m); }

double GyroProfile::effective_k_fringes_per_rad() const {
  if (gyro.k_fringes_per_rad) return *gyro.k_fringes_per_rad;
  return scale_factor_fringes_per_rad(effective_shape(), effective_perimeter_m(), kHeNeWavelength_m);
}

KSource GyroProfile::effective_k_source() const {
  return gyro.k_fringes_per_rad ? gyro.k_source.value_or(KSource::datasheet) : KSource::geometry;
}

double GyroProfile::effective_dither_freq_hz() const {
  return gyro.dither_freq_hz.value_or(defaults::kDitherFreq_hz);
}

double GyroProfile::effective_dither_peak_rate_deg_per_s() const {
  return gyro.dither_peak_rate_deg_per_s.value_or(defaults::kDitherPeakRate_deg_per_s);
}

DecodeMode GyroProfile::effective_decode() const { return readout.decode.value_or(DecodeMode::quadrature); }

EstimatorSettings GyroProfile::effective_estimator() const {
  EstimatorSettings s;
  if (estimator.kind) s.kind = *estimator.kind;
  if (estimator.skip) s.skip = *estimator.skip;
  if (estimator.fit) s.fit = *estimator.fit;
  if (estimator.paper_points) s.paper_points = *estimator.paper_points;
  if (estimator.paper_zero_crossings_only) s.paper_zero_crossings_only = *estimator.paper_zero_crossings_only;
  if (estimator.forgetting) s.forgetting = *estimator.forgetting;
  if (estimator.warmup) s.model_warmup = *estimator.warmup;
  if (estimator.harmonics) s.harmonics = *estimator.harmonics;
  if (estimator.adaptive_memory) s.adaptive_memory = *estimator.adaptive_memory;
  if (estimator.consistency_check) s.consistency_check = *estimator.consistency_check;
  return s;
}

GyroProfile complete(const GyroProfile& p) {
  GyroProfile c = p;
  c.gyro.shape = p.effective_shape();
  c.gyro.perimeter_m = p.effective_perimeter_m();
  c.gyro.k_fringes_per_rad = p.effective_k_fringes_per_rad();
  c.gyro.k_source = p.effective_k_source();
  c.gyro.dither_freq_hz = p.effective_dither_freq_hz();
  c.gyro.dither_peak_rate_deg_per_s = p.effective_dither_peak_rate_deg_per_s();
  c.readout.decode = p.effective_decode();
  const EstimatorSettings e = p.effective_estimator();
  c.estimator.kind = e.kind;
  c.estimator.skip = e.skip;
  c.estimator.fit = e.fit;
  c.estimator.paper_points = e.paper_points;
  c.estimator.paper_zero_crossings_only = e.paper_zero_crossings_only;
  c.estimator.forgetting = e.forgetting;
  c.estimator.warmup = e.model_warmup;
  c.estimator.harmonics = e.harmonics;
  c.estimator.adaptive_memory = e.adaptive_memory;
  c.estimator.consistency_check = e.consistency_check;
  return c;
}

std::string GyroProfile::validate() const {
  auto positive = [](const std::optional<double>& v) { return !v || (std::isfinite(*v) && *v > 0.0); };
  auto non_negative = [](const std::optional<double>& v) { return !v || (std::isfinite(*v) && *v >= 0.0); };
  if (!positive(gyro.perimeter_m)) return fmt::format("gyro.perimeter_m must be > 0 m (got {})", *gyro.perimeter_m);
  if (!positive(gyro.k_fringes_per_rad)) {
    return fmt::format("gyro.k_fringes_per_rad must be > 0 (got {})", *gyro.k_fringes_per_rad);
  }
  if (!positive(gyro.dither_freq_hz)) {
    return fmt::format("gyro.dither_freq_hz must be > 0 Hz (got {})", *gyro.dither_freq_hz);
  }
  if (!positive(gyro.dither_peak_rate_deg_per_s)) {
    return fmt::format("gyro.dither_peak_rate_deg_per_s must be > 0 deg/s (got {})",
                       *gyro.dither_peak_rate_deg_per_s);
  }
  if (!non_negative(lockin.rate_deg_per_s)) {
    return fmt::format("lockin.rate_deg_per_s must be >= 0 deg/s (got {})", *lockin.rate_deg_per_s);
  }
  if (!non_negative(lockin.rate_sigma_deg_per_s)) return "lockin.rate_sigma_deg_per_s must be >= 0 deg/s";
  if (lockin.beta_rad && !std::isfinite(*lockin.beta_rad)) return "lockin.beta_rad must be finite";
  if (!non_negative(lockin.beta_sigma_rad)) return "lockin.beta_sigma_rad must be >= 0 rad";
  if (lockin.beta_drift_rad_per_h && !std::isfinite(*lockin.beta_drift_rad_per_h)) {
    return "lockin.beta_drift_rad_per_h must be finite";
  }
  if (!non_negative(lockin.beta_drift_sigma_rad_per_h)) return "lockin.beta_drift_sigma_rad_per_h must be >= 0 rad/h";
  if (readout.channel_a && readout.channel_b && *readout.channel_a == *readout.channel_b) {
    return "readout.channel_a and readout.channel_b must differ";
  }
  if (calibration.train_fraction && !(*calibration.train_fraction > 0.0 && *calibration.train_fraction < 1.0)) {
    return "calibration.train_fraction must be in (0, 1)";
  }
  // The estimator's own rules (they name the setting: "fit must be >= 5 …").
  if (const std::string why = effective_estimator().validate(); !why.empty()) return "estimator: " + why;
  return {};
}

}  // namespace rlgc::calib
