// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The dither's frequency and peak rate measured from the turnarounds themselves: a real
// dither's resonance is not its data sheet's, and the fit's dither shape should use the
// frequency the gyro really runs at.
//
// Frequency: consecutive turnarounds are half a dither period apart; the mean interval (over
// turnarounds not separated by a reset, and within ±kIntervalTolerance of the expected one, so
// a missed turnaround is not taken for a slow dither) gives f_d = 1/(2·mean). Peak rate: a
// turnaround's curvature is a = 2πK·Ω_d·2πf_d (methods.md §2), so Ω_d = a/(2πK·2πf_d).
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

namespace rlgc {

class DitherMeter {
 public:
  DitherMeter(double nominal_freq_hz, double k_fringes_per_rad);

  void on_turnaround(double time_s, double curvature_rad_per_s2);
  /// Continuity broke: the next interval starts afresh.
  void on_reset() { last_time_s_.reset(); }

  /// Measured once kMinIntervals intervals are in; nullopt before. The mean over every
  /// interval since the start.
  [[nodiscard]] std::optional<double> freq_hz() const;
  /// The frequency the dither runs at now: the same mean over the last kRecentIntervals
  /// intervals (0.32 s at 400 Hz), once freq_hz() is measured and kMinIntervals of them
  /// match. A resonance that moves as the gyro warms leaves freq_hz() behind by half its move;
  /// this follows it (to ≈ 1e-5 of f_d with µs of turnaround timing noise).
  [[nodiscard]] std::optional<double> recent_freq_hz() const;
  [[nodiscard]] std::optional<double> peak_rate_rad_per_s() const;
  /// The frequency the fit should assume: the measured one once known, else the nominal.
  [[nodiscard]] double fit_freq_hz() const { return freq_hz().value_or(nominal_hz_); }
  [[nodiscard]] std::uint64_t intervals() const { return intervals_; }
  /// The dither the turnarounds show when they do not come near the nominal's half period
  /// (a wrong nominal frequency): 1/(2·median interval) of every interval, once kMinIntervals
  /// are in and too few of them matched the nominal to measure it; nullopt otherwise.
  [[nodiscard]] std::optional<double> off_nominal_freq_hz() const;

  /// Intervals averaged before the frequency counts as measured.
  static constexpr std::uint64_t kMinIntervals = 64;
  /// Intervals recent_freq_hz() and off_nominal_freq_hz() take.
  static constexpr std::size_t kRecentIntervals = 256;

 private:
  /// An interval within kIntervalTolerance of the nominal half period: one half cycle, not a
  /// lost turnaround's double or a chattering one's sliver.
  [[nodiscard]] bool is_half_cycle(double interval_s) const;

  double nominal_hz_;
  double k_;
  std::optional<double> last_time_s_;
  double interval_sum_s_ = 0.0;
  std::uint64_t intervals_ = 0;
  double curvature_sum_ = 0.0;
  std::uint64_t curvatures_ = 0;
  // Every interval, matched or not, in a bounded ring, for recent_freq_hz() and
  // off_nominal_freq_hz().
  std::array<double, kRecentIntervals> recent_s_{};
  std::uint64_t all_intervals_ = 0;
};

}  // namespace rlgc
