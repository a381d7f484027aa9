// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The sums from which the edge angle's normal equations are formed (DitherStripper).
//
// Every regressor of the dither fit is x^p times one of four carriers: 1, sin ωu, cos ωu and
// sin 3ωu (the third harmonic's envelope-following column is a cubic's combination of
// x^p·sin 3ωu). An entry of AᵀA is then a sum Σ x^(p+q)·f·g over the crossings, and each
// product f·g of two carriers is a combination of 1, cos 2ωu, sin 2ωu, cos 4ωu, sin 4ωu and
// cos 6ωu:
//   sin² = (1 − cos 2)/2      sin·cos = sin 2/2       sin·sin 3 = (cos 2 − cos 4)/2
//   cos² = (1 + cos 2)/2      cos·sin 3 = (sin 4 + sin 2)/2     sin 3² = (1 − cos 6)/2
// so a crossing adds to 62 sums (products of two of the 18 values formed for it, or one of
// them) where the direct normal equations took 120 products of the 13 regressors and the two
// right-hand sides with each other; and the sums do not depend on the envelope an earlier
// pass found. The right-hand side Σ x^p·f·ψ takes four of the series. Rows are gathered in
// blocks and the sums taken as dot products of the block's contiguous columns (SIMD lanes,
// carrier_moments_kernel.hpp), as the direct normal equations were. Measured on the edge
// angle (bench_compensator, LTO, one core): 445 → 413 ms for the benchmark's 4.59 M events,
// the fitted samples the same to 8e-10 relative.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "rlgc/core/compensator/carrier_moments_kernel.hpp"

namespace rlgc {

/// A regressor's carrier: the function of ωu that x^p multiplies.
enum class Carrier : std::uint8_t { one, sin1, cos1, sin3 };

class CarrierMoments {
 public:
  /// Highest power of x each carrier is multiplied by in a regressor (the stripper's
  /// degrees: the cubic amplitude, the linear quadrature part, the harmonic's cubic envelope
  /// times its own quadratic's first term; c₀ + c₁·x for the carrier 1).
  static constexpr int kMaxSinPower = 3;
  static constexpr int kMaxCosPower = 1;
  static constexpr int kMaxSin3Power = 3;
  static constexpr int kMaxOnePower = 1;
  /// Rows gathered before their sums are taken, and the values each row holds (x¹ … x⁶ and
  /// the carriers' products).
  static constexpr int kBlockRows = 64;
  static constexpr int kColumns = 18;

  /// A beat crossing as the edge fit keeps it: its time and its phase.
  struct Crossing {
    double time_s;
    double psi_rad;
  };

  /// Σ over a run of rows of every series, as one flat array (layout in the .cpp).
  struct Sums {
    static constexpr int kCount = 63;
    std::array<double, kCount> v{};
    Sums& operator+=(const Sums& o);
    /// this += k·o
    void add_scaled(const Sums& o, double k);
  };

  CarrierMoments() = default;
  /// Rows added by add_phases: their x, sin ωu and cos ωu are formed a block at a time.
  CarrierMoments(double omega_rad_per_s, double half_s) : phase_(carrier_moments_kernel::CarrierPhase{omega_rad_per_s, 1.0 / half_s}) {}

  /// One crossing at x = u/h with s = sin ωu, c = cos ωu and ψ its phase (relative to the
  /// window's reference). (Only without the carrier: with it, add_phases.)
  void add(double x, double s, double c, double psi_rad);
  /// Rows of crossings[0], crossings[stride], … below `count`, each at u = time_s − centre_s
  /// from the window's centre with phase psi_rad − psi_ref_rad (CarrierMoments(omega, h)
  /// only); returns how many. (The row count stays in a register: a call per crossing kept it
  /// in memory, a store and a reload per crossing, as flush may read it.)
  std::size_t add_phases(const Crossing* crossings, std::size_t count, std::size_t stride, double centre_s,
                         double psi_ref_rad);
  /// The sums of the rows added since the last end_run (the stripper's runs are the spans
  /// between turnarounds, where the step columns and the applied sum are constant); they are
  /// also part of total().
  Sums end_run();
  /// Every row added since construction or reset (call end_run first).
  [[nodiscard]] const Sums& total() const { return total_; }
  void reset();

  /// Σ x^(p+q)·f·g from sums (p ≤ the carrier's maximum power, q likewise).
  [[nodiscard]] static double product(const Sums& s, Carrier f, int p, Carrier g, int q);
  /// Σ x^p·f
  [[nodiscard]] static double single(const Sums& s, Carrier f, int p);
  /// Σ x^p·f·ψ
  [[nodiscard]] static double with_psi(const Sums& s, Carrier f, int p);

 private:
  void flush();

  std::optional<carrier_moments_kernel::CarrierPhase> phase_;
  static constexpr int kInputs = 4;  // x (or u), sin ωu, cos ωu, ψ
  // Column-major; not zeroed on construction (a window's fit constructs one per pass, and
  // zeroing these 11 KB was ≈ 2 % of `rlgc simulate`): a row is written before it is read,
  // and flush zeroes the rows past the last up to a whole vector.
  alignas(32) std::array<double, static_cast<std::size_t>(kBlockRows) * kInputs> base_;
  alignas(32) std::array<double, static_cast<std::size_t>(kBlockRows) * kColumns> block_;
  int rows_ = 0;
  Sums run_;
  Sums total_;
};

}  // namespace rlgc
