// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// One half cycle's edge fit as DitherStripper made it, and the interfaces through which a
// replay hands earlier fits back to it (docs/compensator.md, "The edge-fit cache").
//
// The fit is ≈ 90 % of a replay's cost on the edges' angle and depends on nothing a replay
// changes: the crossings, the turnaround times and the dither frequency are the recording's,
// and the compensated sample is linear in the steps applied. Its c₀ of the applied sum S is
// Σ_r w_r·(S_r − S_0) + S_0 over the window's runs (the spans between turnarounds, where S
// is constant), the weights w_r from the crossings alone: a record of the weights gives any
// estimator's compensated sample exactly as a fit would have.
#include <array>
#include <cstdint>

namespace rlgc {

struct EdgeFit {
  /// Runs a record holds (a half cycle has three: before, between and after its turnarounds;
  /// a spurious turnaround inside the window adds one).
  static constexpr int kMaxRuns = 6;
  enum class Outcome : std::uint8_t {
    sample,   ///< fitted: the sample below
    dropped,  ///< no sample (too few crossings, a hole, no zero of the dither)
    refit,    ///< more runs than a record holds: a replay fits this window itself
  };

  // The window, as a replay's stripper must see it to take the record (exactly, else it
  // fits afresh from there on).
  std::uint64_t crossings = 0;  ///< crossings the stripper had received when it fitted
  double last_psi_rad = 0.0;    ///< the last one's ψ (its level and the decoder's phase step)
  double turn_before_s = 0.0;
  double turn_after_s = 0.0;
  double omega_rad_per_s = 0.0;

  // What the fit gave.
  Outcome outcome = Outcome::dropped;
  std::uint8_t runs = 0;
  std::int32_t points = 0;  ///< crossings in the window (the next window's centring stride)
  /// Its zero lay where the last window's zero put it (DitherStripper's kSampleAtZeroWithin):
  /// the next window is fitted once, at its own prediction.
  bool prediction_held = false;
  double centre_s = 0.0;    ///< the dither's zero: the sample's time
  double c0_psi_rad = 0.0;  ///< the sample's uncompensated phase
  /// Run r's S is the applied sum after the stripper's kept turnaround run_turn[r] (−1: the
  /// sum before the oldest one kept); run 0 is the window's first.
  std::array<std::int16_t, kMaxRuns> run_turn{};
  std::array<double, kMaxRuns> run_weight{};

  [[nodiscard]] bool same_window(const EdgeFit& o) const {
    return crossings == o.crossings && last_psi_rad == o.last_psi_rad && turn_before_s == o.turn_before_s &&
           turn_after_s == o.turn_after_s && omega_rad_per_s == o.omega_rad_per_s;
  }
};

/// Earlier fits of one gyro, in the order they were made.
class EdgeFitFeed {
 public:
  virtual ~EdgeFitFeed() = default;
  /// The next record (nullptr: none left).
  [[nodiscard]] virtual const EdgeFit* peek() = 0;
  virtual void pop() = 0;
};

/// Receives every fit a stripper makes, in order.
class EdgeFitLog {
 public:
  virtual ~EdgeFitLog() = default;
  virtual void on_fit(const EdgeFit& fit) = 0;
};

}  // namespace rlgc
