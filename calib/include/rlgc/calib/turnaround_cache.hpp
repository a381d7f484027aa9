// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What calibration keeps of one gyro's recording, decoded once: every turnaround's window of
// crossings exactly as the compensator saw it (so a refit with any skip and fit is the very
// fit a session with those settings would make), every dither-free angle sample, and from a
// simulator its truth.
#include <cstdint>
#include <string>
#include <vector>

#include "rlgc/core/compensator/crossing.hpp"
#include "rlgc/core/compensator/estimator.hpp"
#include "rlgc/core/compensator/gyro_compensator.hpp"
#include "rlgc/core/truth.hpp"

namespace rlgc::calib {

struct CachedTurnaround {
  double t_ref_s = 0.0;
  double phase_ref_rad = 0.0;
  std::uint64_t first = 0;     ///< its first crossing in the pool
  std::uint32_t n_before = 0;  ///< crossings before (nearest last), then n_after after
  std::uint32_t n_after = 0;
  std::uint32_t reversals = 1;
  std::uint64_t segment = 0;   ///< resets before it
  std::uint64_t base_tick = 0;  ///< its crossings' ticks are kept relative to this one
  std::int64_t base_level = 0;  ///< and their levels relative to this one
  /// The dither the compensator's fit assumed here (it measures the frequency as it goes).
  double dither_omega_rad_per_s = 0.0;
  /// The quadrature error the compensator had learned by then (TurnaroundWindow).
  double quadrature_error_rad = 0.0;
};
/// A time span of a capture: [from_s, to_s).
struct TimeRange {
  double from_s = 0.0;
  double to_s = 0.0;
  [[nodiscard]] bool contains(double t) const { return t >= from_s && t < to_s; }
  [[nodiscard]] double length_s() const { return to_s - from_s; }
};

struct GyroCapture {
  std::string serial;
  std::string recording;  ///< where it came from (reports)
  double k_fringes_per_rad = 0.0;
  double dither_freq_hz = 0.0;  ///< nominal (the compensator's)
  double phase_step_rad = 0.0;
  /// The card clock the crossings were timed with (their times are kept as ticks).
  double clock_hz = 0.0;
  /// The crossings, compact: tick and level relative to their turnaround's (6 bytes each
  /// instead of 16: the sweep reads every one of them once per window).
  std::vector<std::int32_t> crossing_ticks;
  std::vector<std::int16_t> crossing_levels;
  std::vector<CachedTurnaround> turns;
  std::vector<AngleSample> angles;      ///< uncompensated ψ at each pick-off
  std::vector<TurnaroundTruth> truth;   ///< simulated sources only, in time order

  /// Keeps a window. Its crossings' times must be card ticks times 1/clock_hz (as the
  /// compensator computes them), so that they come back bit for bit. Throws
  /// std::invalid_argument for a window the compact form cannot hold.
  void add(const TurnaroundWindow& w, std::uint32_t reversals, std::uint64_t segment);
  /// Turnaround i as a window; its spans point into `buffer`.
  [[nodiscard]] TurnaroundWindow window(std::size_t i, std::vector<Crossing>& buffer) const;
  /// The span of card time the capture covers (first to last angle sample or turnaround).
  [[nodiscard]] TimeRange extent() const;
  /// Dither-free angle samples per second (the pick-off rate, 2·f_d); 0 without any.
  [[nodiscard]] double angle_rate_hz() const;
};

}  // namespace rlgc::calib
