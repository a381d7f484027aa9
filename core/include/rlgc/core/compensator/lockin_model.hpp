// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The `model` estimator's memory: Ω_L and β learned online from measured turnaround steps.
//
// First-order theory (methods.md §2): Δ = −2πK·Ω_L·√(2π/a)·sin(ψ_v + β ± π/4)
//   = θ1·x1 + θ2·x2, with x = √(2π/a)·[sin(ψ_v ± π/4), cos(ψ_v ± π/4)],
//   θ1 = −2πK·Ω_L·cos β, θ2 = −2πK·Ω_L·sin β.
// Exponentially weighted least squares (recursive, with a forgetting factor) regresses the
// joint-fit steps on x, so slow drift of Ω_L and β is tracked; the prediction θ·x is far less
// noisy than any single fit because it uses only ψ_v and a, which the fit determines well.
// It keeps the weighted information matrix Σλ^k·x·xᵀ and vector Σλ^k·x·y and solves the 2×2
// system each time: the textbook covariance-update form of RLS was measured to lose positive
// definiteness after ≈ 30 000 updates with λ = 0.9995 and then diverge.
#include <algorithm>
#include <array>
#include <cstdint>

namespace rlgc {

class LockinModel {
 public:
  LockinModel(double k_fringes_per_rad, double forgetting);

  /// The regressors of a turnaround.
  [[nodiscard]] static std::array<double, 2> regressors(double vertex_phase_rad,
                                                        double curvature_rad_per_s2,
                                                        bool phase_minimum);
  [[nodiscard]] double predict(const std::array<double, 2>& x) const;
  void update(const std::array<double, 2>& x, double measured_step_rad);

  /// Starts from known constants as if `weight_turnarounds` turnarounds of curvature
  /// `curvature_rad_per_s2` had been seen, spread evenly over the vertex phase: predictions
  /// are usable at once and the prior fades with the forgetting factor.
  void warm_start(double lockin_rad_per_s, double beta_rad, double weight_turnarounds, double curvature_rad_per_s2);

  /// Turnarounds learned from (not counting a warm start's prior).
  [[nodiscard]] std::uint64_t samples() const { return samples_; }
  /// Enough turnarounds (learned, or in the prior) to predict with.
  [[nodiscard]] bool ready(int warmup) const {
    return samples_ + prior_turnarounds_ >= static_cast<std::uint64_t>(std::max(warmup, 0));
  }
  [[nodiscard]] bool warm_started() const { return prior_turnarounds_ > 0; }
  [[nodiscard]] double lockin_rad_per_s() const;
  [[nodiscard]] double beta_rad() const;

 private:
  double k_;
  double lambda_;
  std::array<double, 2> theta_{0.0, 0.0};
  // Weighted information Σλ^k·x·xᵀ (symmetric: xx, xy, yy) and Σλ^k·x·y.
  double info_00_ = 0.0;
  double info_01_ = 0.0;
  double info_11_ = 0.0;
  std::array<double, 2> moment_{0.0, 0.0};
  std::uint64_t samples_ = 0;
  std::uint64_t prior_turnarounds_ = 0;
};

}  // namespace rlgc
