// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The dither-free angle from the beat's own crossings, for benches that wire no dither
// pick-off (docs/compensator.md, "The angle without a pick-off").
//
// Between two turnarounds the beat phase is the input angle plus the dither angle:
//   ψ(t) = c₀ + c₁·x + Σ_{j≤J} p_j·x^j·sin ωu + Σ_{j≤1} q_j·x^j·cos ωu,  u = t − t_c, x = u/h,
// with t_c the midpoint of the half cycle (where the dither angle crosses zero), h half a
// dither period and ω the measured dither frequency. The dither is a carrier whose amplitude
// a polynomial of degree J follows over one period (a high-Q resonator's amplitude moves
// smoothly), with a linear quadrature part (the angle of a rate A(t)·sin ωt has A'/ω in
// quadrature; a slow phase drift too); the input angle moves linearly. c₀ is then the
// dither-free phase at t_c, one sample per half cycle, the pick-off's rate. A stiffening
// flexure adds a third harmonic in phase, Σ_{j≤2} r_j·x^j·sin 3ωu; the lock-in's phase steps at the two
// turnarounds are unknowns too, so that c₀ is the level between them, the one a pick-off
// at the dither's zero reads.
//
// What the model leaves out, and why: x²·cos ωu together with cos ωu and the odd powers of
// sin ωu nearly reproduces a constant over one period, so the fit could no longer tell c₀
// from the dither — the variance of c₀ grows 10⁵-fold (N·(AᵀA)⁻¹₀₀ for the crossings of one
// period: 4.2 with a linear quadrature part, 4·10⁵ with a cubic one); cos 3ωu (a third
// harmonic out of phase) raises it 4-fold, a second harmonic 60-fold (docs/compensator.md). The compensated sample fits the same model to ψ − S(t), S the
// running sum of the steps applied at the turnarounds: the same normal equations with a
// second right-hand side.
#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "rlgc/core/compensator/angle_sample.hpp"

namespace rlgc {

class DitherStripper {
 public:
  /// Degree of the amplitude's polynomial (3: one cubic piece of the dither's amplitude).
  static constexpr int kAmplitudeDegree = 3;
  /// Degree of the quadrature part's polynomial (see above).
  static constexpr int kQuadratureDegree = 1;
  /// Degree of the third harmonic's amplitude polynomial.
  static constexpr int kHarmonicDegree = 2;
  /// Unknowns of the fit: c₀, c₁, the three envelopes' coefficients and the phase steps at
  /// the window's two turnarounds.
  static constexpr int kUnknowns =
      2 + (kAmplitudeDegree + 1) + (kQuadratureDegree + 1) + (kHarmonicDegree + 1) + 2;

  explicit DitherStripper(std::size_t gyro) : gyro_(gyro) {}

  void on_crossing(double time_s, double psi_rad);
  /// A turnaround at time_s; applied_sum_rad is the sum of the steps applied up to and
  /// including it; the window between it and the previous one is fitted once the crossings
  /// half a period past it are in. dither_freq_hz 0: not measured yet, the window waits for
  /// the first turnaround that brings it.
  void on_turnaround(double time_s, double applied_sum_rad, double dither_freq_hz);
  /// Continuity broke (a gap or a lost edge): everything pending is dropped.
  void on_reset(std::uint64_t segment);

  /// Samples completed since the last take (appended, then forgotten here).
  void take(std::vector<AngleSample>& out);

  [[nodiscard]] std::uint64_t windows_fitted() const { return fitted_; }
  [[nodiscard]] std::uint64_t windows_dropped() const { return dropped_; }

  /// The fundamental's amplitude polynomial from an earlier pass, which the third harmonic
  /// then follows (a distortion in proportion to the motion).
  struct Envelope {
    double x_shift = 0.0;  // this pass's x = 0 in the earlier pass's x
    std::array<double, kAmplitudeDegree + 1> amplitude{};
    /// The polynomial in this pass's x, normalised to its value at the earlier pass's centre:
    /// A(x + x_shift)/A(0) = Σ_k g_k·x^k.
    [[nodiscard]] std::array<double, kAmplitudeDegree + 1> powers() const;
  };

 private:
  struct Point {
    double time_s;
    double psi_rad;
  };
  struct Turn {
    double time_s;
    double applied_sum_rad;  // after this turnaround's step
  };
  struct Window {
    double centre_s;
    double half_s;
    double omega_rad_per_s;
    double turn_before_s;  // the half cycle's turnarounds
    double turn_after_s;
  };

  using Vector = Eigen::Matrix<double, kUnknowns, 1>;
  struct Solution {
    Vector psi;      // the model's coefficients for ψ − psi_ref
    Vector applied;  // … and for S − applied_ref
    double psi_ref_rad = 0.0;
    double applied_ref_rad = 0.0;
    int points = 0;  // crossings in the window (fitted or not)
  };

  void fit(const Window& w);
  /// The measured frequency into a window that waited for it; false: its turnarounds are no
  /// half cycle at that frequency.
  static bool take_frequency(Window& w, double dither_freq_hz);
  /// The model fitted to the crossings within ±half_s of centre_s (nullopt: too few, a hole).
  /// `stride`: every stride-th crossing is fitted (the centring passes thin them out).
  [[nodiscard]] std::optional<Solution> solve_at(const Window& w, double centre_s, const Envelope* envelope,
                                                 int stride) const;
  /// Where the fitted dither angle crosses zero, relative to the fit's centre.
  static double dither_zero_offset_s(const Vector& sol, double half_s, double omega_rad_per_s,
                                     const Envelope* envelope);
  void trim();

  std::size_t gyro_;
  std::deque<Point> points_;
  std::deque<Turn> turns_;
  double base_applied_rad_ = 0.0;  // S before the oldest turn kept
  std::deque<Window> pending_;  // in time order; omega 0: waiting for the dither's frequency
  std::size_t awaiting_ = 0;    // … of which waiting
  std::vector<AngleSample> out_;
  std::uint64_t segment_ = 0;
  bool after_reset_ = true;
  std::uint64_t fitted_ = 0;
  std::uint64_t dropped_ = 0;
  int last_window_points_ = 0;  // crossings of the last window fitted
};

}  // namespace rlgc
