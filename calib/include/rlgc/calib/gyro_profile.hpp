// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What rlgc knows of one real gyro: its geometry and scale factor, how it is wired to the
// counter card, the estimator that suits it and its lock-in constants -- the per-serial
// profile that calibration writes and every session reads (docs/gyro-profile.md).
//
// Every field is optional: a profile file says only what it knows, and a session layers
// flags over profiles over recordings over the documented defaults (rlgc::defaults). The
// effective_* accessors give the value a session uses, with the defaults filled in.
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rlgc/core/compensator/estimator.hpp"
#include "rlgc/core/quadrature_decoder.hpp"
#include "rlgc/core/theory.hpp"

namespace rlgc::calib {

inline constexpr const char* kProfileSchema = "rlgc.gyro-profile";
inline constexpr int kProfileSchemaVersion = 1;

/// Where K came from: the cavity geometry (K = 4A/(λL)), a calibration against a known rate
/// (a rate table, earth rate), or the maker's data sheet.
enum class KSource { geometry, calibration, datasheet };
std::optional<KSource> parse_k_source(std::string_view name);
std::string_view to_string(KSource source);

struct GyroSection {
  std::string serial;
  std::optional<CavityShape> shape;
  std::optional<double> perimeter_m;
  std::optional<double> k_fringes_per_rad;
  std::optional<KSource> k_source;
  std::optional<double> dither_freq_hz;
  std::optional<double> dither_peak_rate_deg_per_s;
  friend bool operator==(const GyroSection&, const GyroSection&) = default;
};

struct ReadoutSection {
  std::optional<DecodeMode> decode;
  /// The counter card the gyro is wired to, and its channel group there (0, 1, …): how a
  /// profile finds its gyro on a card that carries several.
  std::optional<std::string> card;
  std::optional<std::uint32_t> group;
  std::optional<std::uint32_t> channel_a;
  std::optional<std::uint32_t> channel_b;
  std::optional<std::uint32_t> channel_pickoff;
  std::optional<double> threshold_a_mv;
  std::optional<double> threshold_b_mv;
  std::optional<double> threshold_pickoff_mv;
  friend bool operator==(const ReadoutSection&, const ReadoutSection&) = default;
};

struct EstimatorSection {
  std::optional<EstimatorKind> kind;
  std::optional<int> skip;
  std::optional<int> fit;
  std::optional<int> paper_points;
  std::optional<bool> paper_zero_crossings_only;
  std::optional<double> forgetting;
  std::optional<int> warmup;
  std::optional<int> harmonics;
  std::optional<bool> adaptive_memory;
  std::optional<bool> consistency_check;
  friend bool operator==(const EstimatorSection&, const EstimatorSection&) = default;
};

/// A drift slope this many standard errors from zero is a drift (calibration fits β along
/// with it, flags either, and a session does not start from a drifting β).
inline constexpr double kDriftSignificance_sigma = 3.0;
/// A fitted drift slope and its standard error: is it a drift?
[[nodiscard]] inline bool drift_is_significant(double slope, double sigma) {
  return sigma > 0.0 && std::abs(slope) > kDriftSignificance_sigma * sigma;
}

/// Ω_L and β with their 1σ uncertainties (from calibration).
struct LockinSection {
  std::optional<double> rate_deg_per_s;
  std::optional<double> rate_sigma_deg_per_s;
  std::optional<double> beta_rad;  ///< when β drifts: as it stood at the end of the calibration data
  std::optional<double> beta_sigma_rad;
  std::optional<double> beta_drift_rad_per_h;  ///< the slope calibration found over its blocks
  std::optional<double> beta_drift_sigma_rad_per_h;
  /// β drifted significantly while the gyro was calibrated: its value at a later session is
  /// unknown, so a session learns Ω_L and β afresh instead of starting the model from them.
  [[nodiscard]] bool beta_drifts() const {
    return beta_drift_rad_per_h && beta_drift_sigma_rad_per_h &&
           drift_is_significant(*beta_drift_rad_per_h, *beta_drift_sigma_rad_per_h);
  }
  /// Ω_L and β to start a model from (a session's, or --check's run as a session would).
  [[nodiscard]] bool warm_starts() const { return rate_deg_per_s && beta_rad && !beta_drifts(); }
  friend bool operator==(const LockinSection&, const LockinSection&) = default;
};

/// How the profile was made (filled by rlgc calibrate).
struct CalibrationSection {
  std::optional<std::string> date_utc;
  std::optional<std::string> software;
  std::vector<std::string> recordings;
  std::optional<std::string> method;
  std::optional<double> train_fraction;
  std::optional<double> data_s;
  friend bool operator==(const CalibrationSection&, const CalibrationSection&) = default;
};

/// What the calibration measured with the chosen settings (filled by rlgc calibrate).
struct QualitySection {
  std::optional<double> arw_train_deg_rth;
  std::optional<double> arw_test_deg_rth;
  std::optional<double> arw_test_lo_deg_rth;
  std::optional<double> arw_test_hi_deg_rth;
  std::optional<double> arw_uncompensated_deg_rth;
  std::optional<double> dither_freq_measured_hz;
  std::optional<double> dither_peak_rate_measured_deg_per_s;
  friend bool operator==(const QualitySection&, const QualitySection&) = default;
};

struct GyroProfile {
  GyroSection gyro;
  ReadoutSection readout;
  EstimatorSection estimator;
  LockinSection lockin;
  CalibrationSection calibration;
  QualitySection quality;

  // The values a session uses: this profile's, else the documented defaults.
  [[nodiscard]] CavityShape effective_shape() const;
  [[nodiscard]] double effective_perimeter_m() const;
  /// K as given, else from the geometry.
  [[nodiscard]] double effective_k_fringes_per_rad() const;
  [[nodiscard]] KSource effective_k_source() const;
  [[nodiscard]] double effective_dither_freq_hz() const;
  [[nodiscard]] double effective_dither_peak_rate_deg_per_s() const;
  [[nodiscard]] DecodeMode effective_decode() const;
  [[nodiscard]] EstimatorSettings effective_estimator() const;

  /// Empty if every value given is usable, else the first problem as "section.key …".
  [[nodiscard]] std::string validate() const;

  friend bool operator==(const GyroProfile&, const GyroProfile&) = default;
};

/// The profile with every value a session uses filled in (the effective ones): what a
/// recording embeds, so that a replay does not depend on the defaults of a later rlgc.
GyroProfile complete(const GyroProfile& profile);

/// Calls f(key, into.field, from.field) for every optional field of a profile, with its
/// TOML key ("gyro.perimeter_m", "estimator.fit", …): how layers of profiles are merged.
/// Not the serial (a layer does not rename a gyro) and not calibration.recordings.
template <typename F>
void for_each_field(GyroProfile& into, const GyroProfile& from, F&& f) {
  f("gyro.shape", into.gyro.shape, from.gyro.shape);
  f("gyro.perimeter_m", into.gyro.perimeter_m, from.gyro.perimeter_m);
  f("gyro.k_fringes_per_rad", into.gyro.k_fringes_per_rad, from.gyro.k_fringes_per_rad);
  f("gyro.k_source", into.gyro.k_source, from.gyro.k_source);
  f("gyro.dither_freq_hz", into.gyro.dither_freq_hz, from.gyro.dither_freq_hz);
  f("gyro.dither_peak_rate_deg_per_s", into.gyro.dither_peak_rate_deg_per_s, from.gyro.dither_peak_rate_deg_per_s);
  f("readout.decode", into.readout.decode, from.readout.decode);
  f("readout.card", into.readout.card, from.readout.card);
  f("readout.group", into.readout.group, from.readout.group);
  f("readout.channel_a", into.readout.channel_a, from.readout.channel_a);
  f("readout.channel_b", into.readout.channel_b, from.readout.channel_b);
  f("readout.channel_pickoff", into.readout.channel_pickoff, from.readout.channel_pickoff);
  f("readout.threshold_a_mv", into.readout.threshold_a_mv, from.readout.threshold_a_mv);
  f("readout.threshold_b_mv", into.readout.threshold_b_mv, from.readout.threshold_b_mv);
  f("readout.threshold_pickoff_mv", into.readout.threshold_pickoff_mv, from.readout.threshold_pickoff_mv);
  f("estimator.kind", into.estimator.kind, from.estimator.kind);
  f("estimator.skip", into.estimator.skip, from.estimator.skip);
  f("estimator.fit", into.estimator.fit, from.estimator.fit);
  f("estimator.paper_points", into.estimator.paper_points, from.estimator.paper_points);
  f("estimator.paper_zero_crossings_only", into.estimator.paper_zero_crossings_only,
    from.estimator.paper_zero_crossings_only);
  f("estimator.forgetting", into.estimator.forgetting, from.estimator.forgetting);
  f("estimator.warmup", into.estimator.warmup, from.estimator.warmup);
  f("estimator.harmonics", into.estimator.harmonics, from.estimator.harmonics);
  f("estimator.adaptive_memory", into.estimator.adaptive_memory, from.estimator.adaptive_memory);
  f("estimator.consistency_check", into.estimator.consistency_check, from.estimator.consistency_check);
  f("lockin.rate_deg_per_s", into.lockin.rate_deg_per_s, from.lockin.rate_deg_per_s);
  f("lockin.rate_sigma_deg_per_s", into.lockin.rate_sigma_deg_per_s, from.lockin.rate_sigma_deg_per_s);
  f("lockin.beta_rad", into.lockin.beta_rad, from.lockin.beta_rad);
  f("lockin.beta_sigma_rad", into.lockin.beta_sigma_rad, from.lockin.beta_sigma_rad);
  f("lockin.beta_drift_rad_per_h", into.lockin.beta_drift_rad_per_h, from.lockin.beta_drift_rad_per_h);
  f("lockin.beta_drift_sigma_rad_per_h", into.lockin.beta_drift_sigma_rad_per_h, from.lockin.beta_drift_sigma_rad_per_h);
  f("calibration.date_utc", into.calibration.date_utc, from.calibration.date_utc);
  f("calibration.software", into.calibration.software, from.calibration.software);
  f("calibration.method", into.calibration.method, from.calibration.method);
  f("calibration.train_fraction", into.calibration.train_fraction, from.calibration.train_fraction);
  f("calibration.data_s", into.calibration.data_s, from.calibration.data_s);
  f("quality.arw_train_deg_rth", into.quality.arw_train_deg_rth, from.quality.arw_train_deg_rth);
  f("quality.arw_test_deg_rth", into.quality.arw_test_deg_rth, from.quality.arw_test_deg_rth);
  f("quality.arw_test_lo_deg_rth", into.quality.arw_test_lo_deg_rth, from.quality.arw_test_lo_deg_rth);
  f("quality.arw_test_hi_deg_rth", into.quality.arw_test_hi_deg_rth, from.quality.arw_test_hi_deg_rth);
  f("quality.arw_uncompensated_deg_rth", into.quality.arw_uncompensated_deg_rth, from.quality.arw_uncompensated_deg_rth);
  f("quality.dither_freq_measured_hz", into.quality.dither_freq_measured_hz, from.quality.dither_freq_measured_hz);
  f("quality.dither_peak_rate_measured_deg_per_s", into.quality.dither_peak_rate_measured_deg_per_s,
    from.quality.dither_peak_rate_measured_deg_per_s);
}

}  // namespace rlgc::calib
