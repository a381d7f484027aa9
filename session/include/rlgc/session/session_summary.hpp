// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What a session measured, as typed values in SI units (rad, s); to_json() writes them in
// the units a gyro engineer reads (deg/√h, deg/h, µs) under the keys of `rlgc bench --json`.
// A figure that could not be measured is a Figure without a value and with the reason: JSON
// null (the reasons under "not_measured"), "n/a (reason)" when printed.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rlgc/core/analysis/session_summary.hpp"
#include "rlgc/core/compensator/gyro_compensator.hpp"
#include "rlgc/core/truth_stats.hpp"

namespace rlgc::session {

/// A measured value, or why there is none.
struct Figure {
  std::optional<double> value;
  std::string why_not;

  static Figure of(double v) { return Figure{v, {}}; }
  static Figure missing(std::string why) { return Figure{std::nullopt, std::move(why)}; }
  [[nodiscard]] explicit operator bool() const { return value.has_value(); }
  [[nodiscard]] double operator*() const { return *value; }
};

/// One compensator's results on one gyro.
struct CompensationFigures {
  std::string compensator;
  EstimatorKind estimator = EstimatorKind::model;
  CompensatorCounters counters;
  std::uint64_t lost_edges = 0;
  std::size_t turnarounds_kept = 0;  ///< turnaround records the figures are computed from
  /// How long after a turnaround its correction was known: `skip + fit` crossings later.
  std::optional<double> latency_mean_us;
  std::optional<double> latency_max_us;
  /// Against the simulator's truth (simulated sources only).
  std::optional<TruthComparison> truth;
  /// End of the model's learning phase: the figures describe the steady state after it.
  double learning_s = 0.0;
  std::size_t angle_samples = 0;
  /// Turned between the first and the last angle sample kept (nullopt: no sample kept).
  std::optional<double> angle_turned_uncompensated_deg;
  std::optional<double> angle_turned_compensated_deg;
  /// Where the angle came from: the pick-off, or the edges' fit of the dither motion.
  AngleSource angle_source = AngleSource::pickoff;
  /// edges only: half-cycle windows fitted, and dropped (too few crossings, a hole, no zero).
  std::uint64_t edge_angle_windows = 0;
  std::uint64_t edge_angle_dropped = 0;
  std::uint64_t edge_angle_from_cache = 0;  ///< windows whose fit an earlier replay's cache gave
  /// pickoff only: samples whose time the neighbouring periods' fit set, and those kept as
  /// stamped (the dither's phase moved more than the tick's rounding explains; pickoff_smoother.hpp).
  std::uint64_t pickoff_times_fitted = 0;
  std::uint64_t pickoff_times_kept = 0;
  /// pickoff only: the detector as the crossings around the pick-offs show it (quadrature
  /// error, comparator offsets; level_pattern.hpp), and how many fits it is learned from.
  std::optional<LevelPattern::Readout> readout;
  std::uint64_t readout_fits = 0;
  /// Why there is no readout figure (for "n/a").
  [[nodiscard]] std::string no_readout_reason() const;
  AllanResult allan_uncompensated;  ///< of the dither-free rate, rad/s
  AllanResult allan_compensated;
  std::optional<double> lockin_rad_per_s;  ///< learned (nullopt: nothing to learn from)
  std::optional<double> beta_rad;
  std::uint64_t model_turnarounds_learned = 0;
  /// model only: how its predictions held up against the fits (step_corrector.hpp), counted
  /// once the model has filled its longest memory after learning (a young model is blended
  /// with the fits as it should be, and that is no verdict on the gyro).
  struct ModelHealthFigures {
    std::uint64_t learning = 0;
    std::uint64_t consistent = 0;
    std::uint64_t blended = 0;
    std::uint64_t fallback = 0;
    std::optional<double> mean_weight;  ///< of the prediction in the applied steps, after learning (none applied: nullopt)
    double memory_turnarounds = 0.0;  ///< of the predicting filter at the end
    bool trend = false;
    std::vector<double> harmonics;  ///< learned h_n, n = 2 … (empty until the model has learned)
    /// The comparators' apparent step at a phase maximum (hysteresis; step_corrector.hpp):
    /// the running mean, and whether it stood clear of its noise and was taken out.
    std::optional<double> comparator_step_rad;
    bool comparator_step_taken_out = false;
    /// "consistent", or what went wrong and how often.
    [[nodiscard]] std::string verdict() const;
  };
  std::optional<ModelHealthFigures> model_health;
  /// The dither as measured from the turnarounds (nullopt: too few of them): its frequency
  /// a mean since the start, and over its last half cycles (DitherMeter::recent_freq_hz, where a
  /// warming gyro's resonance has moved to).
  std::optional<double> dither_freq_measured_hz;
  std::optional<double> dither_freq_recent_hz;
  std::optional<double> dither_peak_rate_measured_rad_per_s;
  double dither_freq_nominal_hz = 0.0;
  /// The dither the turnarounds showed when it was too far from the nominal to be measured
  /// (DitherMeter::off_nominal_freq_hz: a wrong nominal frequency).
  std::optional<double> dither_freq_off_nominal_hz;
  double latitude_rad = 0.0;   ///< for the alignment times
  double accuracy_rad = 0.0;
  /// The dither-free angle for reports: (card s, uncompensated deg, compensated deg) since
  /// the first sample kept, every n-th sample so that at most kAngleSeriesPoints remain.
  std::vector<std::array<double, 3>> angle_series;
  static constexpr std::size_t kAngleSeriesPoints = 2000;

  [[nodiscard]] Figure output_rate_hz() const;
  /// Why there is no angle to give figures from (for "n/a").
  [[nodiscard]] const char* no_angles_reason() const;
  [[nodiscard]] Figure arw_allan_rad_per_rt_s(bool compensated) const;
  /// The 95 % interval of that ARW (NoiseTerms::arw_lo, arw_hi): how well the record's length
  /// pins it down.
  [[nodiscard]] Figure arw_allan_bound_rad_per_rt_s(bool compensated, bool upper) const;
  /// Why that ARW, though fitted, is not measured (its 95 % upper bound an order of magnitude
  /// above it: the record allows a walk that large); nullopt where it is, or where it is
  /// missing for a reason of its own.
  [[nodiscard]] std::optional<std::string> arw_unresolved(bool compensated) const;
  [[nodiscard]] Figure rw_true_rad_per_rt_s(bool compensated) const;
  [[nodiscard]] Figure rw_ratio() const;
  /// The applied steps against the true ones: correlation, and slope (1 = unbiased scale).
  [[nodiscard]] Figure truth_step_corr() const;
  [[nodiscard]] Figure truth_step_slope() const;
  /// The lock-in constants the model learned (n/a, with why, until it has solved for them).
  [[nodiscard]] Figure learned_lockin_rad_per_s() const;
  [[nodiscard]] Figure learned_beta_rad() const;
  /// What the counters say about the signal when it is not a dithered gyro's quadrature beat
  /// (a wrong mapping, a missing channel): one sentence each; empty for a healthy signal.
  [[nodiscard]] std::vector<std::string> signal_warnings() const;
  /// When the angle's white noise hides the compensated walk that the uncompensated one shows:
  /// how loud that noise is, and what reads the walk (a pick-off that is wired, a longer
  /// record). One sentence; empty otherwise.
  [[nodiscard]] std::vector<std::string> angle_warnings() const;
  /// Eq. 2 from the Allan ARW (what a real gyro offers); n/a where that ARW is not resolved.
  [[nodiscard]] Figure alignment_time_s(bool compensated) const;
  [[nodiscard]] nlohmann::json to_json() const;
};

/// The virtual gyro's own figures, independent of any estimator.
struct SimulatorFigures {
  double duration_s = 0.0;
  double k_fringes_per_rad = 0.0;
  double rw_theory_rad_per_rt_s = 0.0;  ///< eq. 6
  TruthSummary truth;
};

struct GyroSummary {
  std::string serial;
  std::uint64_t events = 0;
  std::optional<SimulatorFigures> simulator;
  std::vector<CompensationFigures> compensations;  ///< one per compensator, in config order
  /// Keys of the first compensator's figures at the top level (a session runs one as a
  /// rule); with several, all of them under "compensators".
  [[nodiscard]] nlohmann::json to_json() const;
};

struct UsbFigures {
  std::uint64_t transfers = 0, packets = 0, heartbeats = 0, lost_packets = 0, device_overflows = 0, bad_packets = 0,
                host_overruns = 0, stalls = 0;
  std::size_t max_handoff_depth_transfers = 0;
  unsigned reconnects = 0;
};

struct RecordingFigures {
  std::string path;
  std::uint64_t bytes = 0, chunks = 0, events_written = 0, events_dropped = 0;
  std::size_t max_queue_events = 0;
  unsigned files = 1;
  std::string error;  ///< first write error ("" none): the file is intact up to its last chunk
  /// Rows of the turnaround table written into the recording, and dropped (queue full).
  std::uint64_t turnaround_rows = 0, turnaround_rows_dropped = 0;
};

/// A file source's own account: how the file ends, what it could not use.
struct FileFigures {
  std::string format;  ///< "rlgc recording v1", "PicoHarp T2", …
  std::string end_reason;
  std::uint64_t chunks_bad = 0;
  std::vector<std::string> problems;
  std::uint64_t overflows = 0;         ///< PTU
  std::uint64_t unmapped_records = 0;  ///< PTU: records on inputs --map does not use
};

struct SessionSummary {
  std::string source_kind;
  std::string source_identity;
  std::string description;
  std::string ended;       ///< "duration reached", "stopped", "source ended"
  std::string source_end;  ///< the source's own reason ("" none): unplugged, link dead …
  std::uint64_t events = 0;
  std::uint64_t gaps = 0;
  double wall_time_s = 0.0;
  double card_time_s = 0.0;
  double cpu_s = 0.0;
  double max_rss_mb = 0.0;
  std::optional<double> pacing_max_lag_s;
  /// The live view's refresh: the interval asked for and the longest the session took
  /// between two snapshots (nullopt: no observer asked for snapshots).
  std::optional<double> snapshot_interval_s;
  std::optional<double> snapshot_max_gap_s;
  std::optional<UsbFigures> usb;
  std::optional<RecordingFigures> recording;
  std::optional<FileFigures> file;
  std::vector<GyroSummary> gyros;
  std::vector<std::string> notes;  ///< what the set-up chose or overrode, once each

  [[nodiscard]] double cpu_percent_of_one_core() const { return wall_time_s > 0.0 ? 100.0 * cpu_s / wall_time_s : 0.0; }
  [[nodiscard]] nlohmann::json to_json() const;
};

}  // namespace rlgc::session
