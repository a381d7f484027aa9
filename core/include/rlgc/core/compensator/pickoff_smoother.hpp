// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The pick-off angle's times, smoothed over neighbouring dither periods.
//
// A pick-off angle sample is the beat phase ψ at a zero crossing of the dither angle, where the
// beat runs at its peak rate ψ̇ (≈ 1e6 rad/s). The card stamps that crossing to its clock tick,
// so the sample carries an error ψ̇·δt with δt the tick's rounding. When the dither period is
// not a whole number of ticks (any real dither against any real clock), δt is a sawtooth that
// walks through the tick from one period to the next: a deterministic pattern with spectral
// lines from a few hertz up, which bends the Allan curve where the random walk is fitted
// (a 415 Hz dither on a 100 MHz card: the compensated Allan ARW 28 % above the truth).
//
// The dither is a high-Q resonator: its phase changes smoothly over a few periods. So each
// crossing's time is replaced by a quadratic fit (in the period number) to the crossings of the
// same direction within ±half_width_periods, and the sample moved along the beat to that time:
// ψ += ψ̇·(t_fit − t_stamped). The fit averages the rounding over 2·half_width + 1 crossings;
// rising and falling crossings are fitted apart (a pick-off comparator's offset moves them
// opposite ways). Which crossings share the centre's direction is told by their time, an even
// number of half periods away, not by the edge the source reports: a time tagger may put the
// pick-off's zero crossings on one input with one edge. A fit whose residual is more than kMaxResidualToRounding times what the
// tick's rounding explains (tick/√12) means the stamps carry more than rounding — the dither's
// phase moving on this scale, or a source's timing jitter — and the stamped time is then kept
// (counted in kept_raw()): nothing is smoothed that the rounding does not account for.
//
// Nor is a rounding that does not walk. When the period is a whole number of ticks the
// rounding is one constant per direction, and a little timing jitter (a tenth of a tick)
// turns it into white noise from crossing to crossing; a fit over ±8 periods then averages
// that noise into an error shared by neighbouring samples, a bump in the Allan curve at tens
// of milliseconds that the noise-term fit reads as random walk (100 MHz, 400 Hz, 1 ns of
// jitter: the compensated Allan ARW 1.29× the truth smoothed, 0.96× with the stamps). A
// walking rounding leaves residuals correlated from one period to the next; white noise
// leaves them anti-correlated (−3/17 = −0.18 for a quadratic through 17 points). So the
// lag-one correlation of the fits' residuals, pooled over the last kWalkMemory_fits fits, must
// exceed kMinWalkCorrelation for the fitted times to be used (measured: +0.19 for a 415 Hz
// dither on 100 MHz, +0.09 with 1 ns of jitter added, −0.18 with 3 ns, where the stamps are
// better; −0.18 on the whole-tick period with or without jitter).
#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <span>
#include <vector>

#include "rlgc/core/compensator/angle_sample.hpp"

namespace rlgc {

struct PickoffSmoothing {
  /// Same-direction crossings fitted on each side (0: off, the stamped times are used).
  /// 8 periods (±19 ms at 415 Hz): 3 left the rounding's pattern worse than the stamps on a
  /// detuned dither, 5 and more removed it (docs/compensator.md).
  int half_width_periods = 8;
  /// The timestamps' resolution: what the fit's residual is judged against (0: unknown, the
  /// stamped times are kept).
  double tick_s = 0.0;

  static constexpr int kMaxHalfWidth_periods = 64;
};

class PickoffSmoother {
 public:
  /// Throws std::invalid_argument for a half width beyond kMaxHalfWidth_periods.
  explicit PickoffSmoother(const PickoffSmoothing& settings);

  /// A sample at a stamped pick-off crossing; `beat_rate_rad_per_s` is dψ/dt there.
  /// Samples whose neighbours are in are appended to `out`, in time order.
  void push(const AngleSample& sample, double beat_rate_rad_per_s, double dither_freq_hz,
            std::vector<AngleSample>& out);
  /// Continuity broke (or the stream ended): emit what is held, fitted with the neighbours it has.
  void flush(std::vector<AngleSample>& out);

  [[nodiscard]] std::uint64_t smoothed() const { return smoothed_; }
  [[nodiscard]] std::uint64_t kept_raw() const { return kept_raw_; }

  /// Residual RMS over the rounding's (tick/√12) beyond which a fit is not trusted.
  static constexpr double kMaxResidualToRounding = 2.0;
  /// Fewer same-direction crossings than this in the span and the stamped time is kept.
  static constexpr int kMinPoints = 5;
  /// The residuals' pooled lag-one correlation above which the rounding walks (white: −0.18).
  static constexpr double kMinWalkCorrelation = 0.0;
  /// Fits the pooled correlation remembers (≈ 0.3 s at 800 pick-offs a second).
  static constexpr double kWalkMemory_fits = 256.0;
  /// Fits pooled before the correlation decides (its spread then ±0.25/√32 ≈ ±0.04).
  static constexpr std::uint64_t kWalkWarmup_fits = 32;

 private:
  struct Held {
    AngleSample sample;
    double beat_rate_rad_per_s = 0.0;
    std::int64_t halves = 0;  // half dither periods since the first sample held
  };
  /// A same-direction neighbour in a centre's fit: periods from the centre, and its stamped
  /// time less the centre's and n periods.
  struct FitPoint {
    double n = 0.0;
    double y = 0.0;
  };
  /// Same-direction crossings a fit can hold: the centre and kMaxHalfWidth on each side.
  static constexpr std::size_t kMaxFitPoints = 2 * PickoffSmoothing::kMaxHalfWidth_periods + 1;
  void emit_front(std::vector<AngleSample>& out);
  /// Adds a trusted fit's residuals (over its points, in period order) to the pooled
  /// lag-one correlation.
  void learn_walk(std::span<const FitPoint> points, const Eigen::Vector3d& coef);
  /// Does the stamps' rounding walk from period to period (rather than being white noise)?
  [[nodiscard]] bool rounding_walks() const;
  /// Half periods from a centre to the farthest same-direction neighbour it is fitted with.
  [[nodiscard]] std::int64_t span_halves() const { return 2 * static_cast<std::int64_t>(settings_.half_width_periods); }

  PickoffSmoothing settings_;
  std::deque<Held> held_;
  std::size_t next_ = 0;  // index in held_ of the oldest sample not yet emitted
  double period_s_ = 0.0;
  std::uint64_t smoothed_ = 0;
  std::uint64_t kept_raw_ = 0;
  double lag_sum_s2_ = 0.0;     ///< Σ r_i·r_{i−1} of the fits, exponentially forgotten
  double square_sum_s2_ = 0.0;  ///< Σ r_i² of the same fits
  std::uint64_t walk_fits_ = 0;
};

}  // namespace rlgc
