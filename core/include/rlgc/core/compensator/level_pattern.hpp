// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Where the comparators really switch within a fringe, learned at the beat's fastest.
//
// The decoder puts crossing k at ψ = level·step exactly. Real comparators do not switch
// there: an offset o on A moves its two levels by ∓asin(o) (one up, one down), an offset on B
// its two the same way, and a quadrature error q (B ∝ cos(ψ + q)) moves both of B's levels by
// −q against A's. Each level of a fringe thus carries a fixed phase error δ(level mod P)
// (P = 4 levels a fringe in quadrature, 2 with one comparator), the same whichever way ψ
// moves, and constant while the detector is. Its mean over a fringe is a constant phase,
// invisible; the rest is a pattern of P − 1 numbers.
//
// The pick-off angle samples ψ at each dither zero crossing from the crossings around it.
// With the pattern there, that sample is off by an amount that depends on where in the fringe
// the pick-off falls, which the input rate and the lock-in's steps move slowly from one sample
// to the next: a coloured angle error that the Allan curve shows where the random walk is
// fitted (28 cm, 100 MHz, 30 s: a quadrature error of 0.05 rad made the compensated Allan ARW
// 0.000498 deg/√h against a true 0.000149; offsets of +5 % and −3 % left no τ^-½ part to
// fit at all). So the pattern is estimated where it is seen cleanly — around each pick-off,
// where ψ is near its peak rate and smooth (the dither's rate is at its extreme: a cubic in
// time over ±kSideCrossings crossings is exact to < 1e-5 rad) — and taken out of the levels.
//
// Every kFitEvery-th pick-off's crossings give one least-squares fit: ψ_k = p0 + p1·u + p2·u²
// + p3·u³ + the pattern's P − 1 coefficients, u the crossing's time from the pick-off in
// crossing spacings. The pattern's coefficients are averaged over the last kMemory_fits fits
// (an exponential mean, a plain mean until then): one fit's are noisy (the card's tick), the
// detector's pattern is not. Every pick-off's ψ is the cubic alone, fitted to the levels with
// the pattern as learned taken out.
#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "rlgc/core/compensator/crossing.hpp"

namespace rlgc {

class LevelPattern {
 public:
  /// Crossings on each side of a pick-off a fit takes.
  static constexpr int kSideCrossings = 8;
  /// Every pick-off's crossings give its ψ; every kFitEvery-th also a fit of the pattern. An
  /// odd number: rising and falling pick-offs then take turns in the fits, and the lock-in's
  /// ripple at the peak rate (≈ 5e-4 rad, of opposite sign in the two directions) cancels in
  /// the mean (every fourth, all of one direction, left it in: an offset of 3e-4 on A).
  static constexpr std::uint64_t kFitEvery = 3;
  /// Pattern fits averaged (≈ 4 s of a 400 Hz dither's 267 fits a second): the card's tick
  /// averages out to ≈ 3 % of one fit's noise, and a detector drifting with temperature is
  /// followed within seconds.
  static constexpr double kMemory_fits = 1024.0;
  /// Fits before the pattern is applied: a mean over fewer is mostly the tick's noise.
  static constexpr std::uint64_t kMinFits = 32;

  /// `phase_step_rad`: π/2 in quadrature (4 levels a fringe), π with one comparator (2).
  explicit LevelPattern(double phase_step_rad);

  /// ψ and dψ/dt at a pick-off.
  struct BeatAt {
    double psi_rad = 0.0;
    double rate_rad_per_s = 0.0;
  };
  /// One pick-off: `around` are consecutive crossings in time order, the pick-off at
  /// `time_s` between them. Only a monotonic run (no reversal) with at least kSideCrossings
  /// on each side is fitted; anything else is ignored (nullopt). The fit updates the pattern
  /// and gives ψ and dψ/dt at `time_s` from its cubic with the pattern as now learned taken
  /// out of the levels: what the pick-off angle samples. Over 2·kSideCrossings crossings that
  /// averages their timing noise, which the line through the two around the pick-off did not
  /// (docs/compensator.md, "The level pattern").
  std::optional<BeatAt> add(std::span<const Crossing> around, double time_s);

  /// δ: the phase at which the crossing of this level really lies, less level·step (0 until
  /// kMinFits fits are in).
  [[nodiscard]] double error_rad(std::int64_t level) const {
    return learned() ? error_rad_[static_cast<std::size_t>(slot(level))] : 0.0;
  }
  /// ψ at a crossing of this level: level·step + δ.
  [[nodiscard]] double phase_rad(std::int64_t level) const {
    return static_cast<double>(level) * step_rad_ + error_rad(level);
  }
  [[nodiscard]] std::uint64_t fits() const { return fits_; }
  /// kMinFits fits are in: the pattern is applied.
  [[nodiscard]] bool learned() const { return fits_ >= kMinFits; }
  /// Pick-offs whose crossings were a clean stretch (each gave a ψ).
  [[nodiscard]] std::uint64_t pickoffs() const { return pickoffs_; }
  [[nodiscard]] int levels_per_fringe() const { return levels_; }

  /// Quadrature only: q for B ∝ cos(ψ + q), the part of the pattern that moves B's levels
  /// (1 and 3 of a fringe) against A's (0 and 2): (δ0 − δ1 + δ2 − δ3)/2. 0 with one comparator
  /// or until kMinFits fits are in.
  [[nodiscard]] double quadrature_error_rad() const {
    if (levels_ != kMaxLevels || !learned()) return 0.0;
    return 0.5 * (error_rad_[0] - error_rad_[1] + error_rad_[2] - error_rad_[3]);
  }

  /// The pattern read as the detector's constants, for the summary: B ∝ cos(ψ + q) and
  /// comparators switching at o_a, o_b (fractions of the amplitude; A's levels 0 and 2 of a
  /// fringe lie at −asin o_a and π + asin o_a). nullopt until kMinFits fits are in.
  struct Readout {
    double quadrature_error_rad = 0.0;  ///< 0 with one comparator
    double offset_a = 0.0;
    std::optional<double> offset_b;  ///< quadrature only
  };
  [[nodiscard]] std::optional<Readout> readout() const;

  static constexpr int kMaxLevels = kMaxLevelsPerFringe;
  /// δ by place in the fringe (level_in_fringe), zeros until kMinFits fits are in.
  [[nodiscard]] std::array<double, kMaxLevels> errors_rad() const {
    return learned() ? error_rad_ : std::array<double, kMaxLevels>{};
  }

 private:
  [[nodiscard]] int slot(std::int64_t level) const { return level_in_fringe(level, levels_); }
  /// A monotonic run of crossings, at least kSideCrossings on each side of `time_s`.
  [[nodiscard]] static bool clean_stretch(std::span<const Crossing> around, double time_s);
  /// The fit of one pick-off with K unknowns (the cubic's four and the pattern's).
  template <int K>
  std::optional<BeatAt> learn(std::span<const Crossing> around, double time_s);
  void update_errors();

  double step_rad_;
  int levels_;
  std::uint64_t fits_ = 0;
  std::uint64_t pickoffs_ = 0;
  /// The pattern's mean coefficients (P − 1 of them) and δ per level from them.
  std::array<double, kMaxLevels - 1> coefficient_{};
  std::array<double, kMaxLevels> error_rad_{};
};

}  // namespace rlgc
