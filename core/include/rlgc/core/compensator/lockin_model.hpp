// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The `model` estimator's memory: the lock-in constants learned online from measured
// turnaround steps.
//
// First-order theory (methods.md §2), with harmonics Ω_L·h_n·sin(nψ + β_n) of the lock-in term:
//   Δ = Σ_n −2πK·Ω_L·h_n·√(2π/(n·a))·sin(n·ψ_v + β_n ± π/4) = θ·x,
//   x_n = √(2π/(n·a))·[sin(n·ψ_v ± π/4), cos(n·ψ_v ± π/4)],
//   θ_n = −2πK·Ω_L·h_n·(cos β_n, sin β_n)   (h_1 = 1, β_1 = β).
// Exponentially weighted least squares regresses the joint-fit steps on x; the prediction
// θ·x is far less noisy than any single fit because it uses only ψ_v and a, which the fit
// determines well. Each filter keeps the weighted information matrix Σλ^k·x·xᵀ and vector
// Σλ^k·x·y and solves them (the covariance-update form of RLS was measured to lose positive
// definiteness after ≈ 30 000 updates with λ = 0.9995 and then diverge).
//
// Tracking: the constants of a real gyro drift (a warming gyro moves β by up to ~1 rad/s),
// and no single memory suits both a drifting and a steady gyro. With `adaptive`, a bank of
// filters runs side by side — memories of 1/(1 − λ), ¼, 1/16 and 1/64 of it, and two that also
// fit a linear trend of θ (a ramp is then followed without lag), each with every harmonic and
// with the first-order term alone — each scored by its own out-of-sample prediction
// residuals; the best recent scorer predicts, a more complex filter (shorter memory, trend,
// harmonics) only when it beats the simpler ones by a margin per step of complexity.
#include <algorithm>
#include <array>
#include <cstdint>
#include <type_traits>
#include <variant>
#include <vector>

#include <Eigen/Core>

namespace rlgc {

/// Most lock-in harmonics (the fundamental included) a model may carry.
inline constexpr int kMaxLockinHarmonics = 3;
inline constexpr int kMaxLockinUnknowns = 2 * kMaxLockinHarmonics;

using LockinRegressors = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxLockinUnknowns, 1>;

struct LockinModelShape {
  int harmonics = 1;      ///< 1: the first-order term only
  bool adaptive = false;  ///< a bank of memories (and trends), else one filter of the given λ
};

/// One exponentially weighted least-squares filter of the steps on the first N regressors,
/// with an optional linear trend of θ per turnaround. Fixed sizes (N = 2, 4, 6), so each
/// update and solve is unrolled: a bank updates a dozen of these at every turnaround.
template <int N, bool Trend>
class LockinFilter {
 public:
  static constexpr int kUnknowns = N;  ///< 2 per harmonic carried
  static constexpr int kState = Trend ? 2 * N : N;

  /// `solve_every`: re-solve after this many updates (1: every turnaround); a young filter
  /// sooner, after 1/32 of the turnarounds it has learned.
  LockinFilter(double forgetting, int solve_every);

  /// The step of the next turnaround (a trend filter moves its level on to it).
  [[nodiscard]] double predict(const LockinRegressors& x) const;
  void update(const LockinRegressors& x, double measured_step_rad);
  /// A prior: θ known with the information `info` (per unknown) on every unknown.
  void warm_start(const LockinRegressors& theta, const LockinRegressors& info);

  /// θ at the next turnaround.
  [[nodiscard]] LockinRegressors theta() const;
  [[nodiscard]] double memory_turnarounds() const { return 1.0 / (1.0 - lambda_); }
  /// θ has come from a solve over learned turnarounds since the start or the last warm start
  /// (before that it is zero, or a warm start's prior).
  [[nodiscard]] bool solved() const { return solved_; }
  static constexpr bool kTrend = Trend;

 private:
  void solve();
  void shift_origin();
  [[nodiscard]] Eigen::Matrix<double, N, 1> next_level() const;

  double lambda_;
  int solve_every_;
  int since_solve_ = 0;
  double learned_ = 0.0;  // turnarounds updated with: a young filter's θ rests on these, not its memory
  double weight_ = 1.0;  // of the latest turnaround in info_ and moment_ (1/λ more each turnaround)
  int lag_ = 0;          // trend: turnarounds from the state's origin to the latest one
  bool solved_ = false;
  Eigen::Matrix<double, kState, kState> info_ = Eigen::Matrix<double, kState, kState>::Zero();
  Eigen::Matrix<double, kState, 1> moment_ = Eigen::Matrix<double, kState, 1>::Zero();
  Eigen::Matrix<double, kState, 1> theta_ = Eigen::Matrix<double, kState, 1>::Zero();  // at the last solve
};

class LockinModel {
 public:
  LockinModel(double k_fringes_per_rad, double forgetting, LockinModelShape shape = {});

  /// The first-order regressors of a turnaround (the fundamental only).
  [[nodiscard]] static std::array<double, 2> first_order_regressors(double vertex_phase_rad,
                                                                    double curvature_rad_per_s2,
                                                                    bool phase_minimum);
  /// The regressors of this model (every harmonic it carries).
  [[nodiscard]] LockinRegressors regressors(double vertex_phase_rad, double curvature_rad_per_s2,
                                            bool phase_minimum) const;
  [[nodiscard]] double predict(const LockinRegressors& x) const {
    return std::visit([&x](const auto& f) { return f.predict(x); }, best());
  }
  void update(const LockinRegressors& x, double measured_step_rad);

  /// Starts from known constants as if `weight_turnarounds` turnarounds of curvature
  /// `curvature_rad_per_s2` had been seen, spread evenly over the vertex phase: predictions
  /// are usable at once and the prior fades with the forgetting factor. Harmonics start at 0
  /// with the same weight.
  void warm_start(double lockin_rad_per_s, double beta_rad, double weight_turnarounds, double curvature_rad_per_s2);

  /// Turnarounds learned from (not counting a warm start's prior).
  [[nodiscard]] std::uint64_t samples() const { return samples_; }
  /// Enough turnarounds (learned, or in the prior) to predict with.
  [[nodiscard]] bool ready(int warmup) const {
    return samples_ + prior_turnarounds_ >= static_cast<std::uint64_t>(std::max(warmup, 0));
  }
  [[nodiscard]] bool warm_started() const { return prior_turnarounds_ > 0; }
  /// The predicting filter's constants come from the turnarounds it learned (a solve since
  /// the start or the warm start): only then are Ω_L and β a measurement — before it they are
  /// zero (β then reads as ±π) or the prior.
  [[nodiscard]] bool learned() const {
    return std::visit([](const auto& f) { return f.solved(); }, best());
  }
  /// The fundamental's Ω_L and β, and harmonic n's relative amplitude h_n (n ≥ 2), as the
  /// predicting filter has them.
  [[nodiscard]] double lockin_rad_per_s() const;
  [[nodiscard]] double beta_rad() const;
  [[nodiscard]] double harmonic_relative(int n) const;
  [[nodiscard]] int harmonics() const { return shape_.harmonics; }
  /// Harmonics the predicting filter carries (the bank may prefer the first-order term).
  [[nodiscard]] int harmonics_in_use() const {
    return std::visit([](const auto& f) { return static_cast<int>(f.theta().size() / 2); }, best());
  }
  /// The predicting filter's memory (turnarounds) and whether it follows a trend.
  [[nodiscard]] double memory_turnarounds() const {
    return std::visit([](const auto& f) { return f.memory_turnarounds(); }, best());
  }
  [[nodiscard]] bool tracking_trend() const {
    return std::visit([](const auto& f) { return std::decay_t<decltype(f)>::kTrend; }, best());
  }
  /// θ's harmonics (if any) stand clear of the joint fits' own second-order bias: their step
  /// amplitude exceeds a multiple of δ²/(2π), δ the first-order step amplitude (lockin_model.cpp,
  /// kHarmonicFloor). Only such a filter may predict. zone_s = √(2π/a) of the turnaround.
  [[nodiscard]] static bool harmonics_resolved(const LockinRegressors& theta, double zone_s);
  /// The predicting filter is one of the longest memory without trend (a steady gyro's).
  [[nodiscard]] bool steady() const { return !tracking_trend() && memory_turnarounds() >= longest_memory_turnarounds_; }

 private:
  using AnyFilter = std::variant<LockinFilter<2, false>, LockinFilter<4, false>, LockinFilter<6, false>,
                                 LockinFilter<2, true>, LockinFilter<4, true>, LockinFilter<6, true>>;
  static AnyFilter make_filter(int unknowns, double forgetting, bool trend, int solve_every);
  [[nodiscard]] const AnyFilter& best() const { return filters_[best_]; }

  double k_;
  LockinModelShape shape_;
  std::vector<AnyFilter> filters_;
  std::vector<double> score_;  // EWMA of each filter's squared out-of-sample residual
  std::vector<double> complexity_;  // steps from the longest first-order filter
  std::size_t best_ = 0;
  double longest_memory_turnarounds_ = 0.0;
  std::uint64_t samples_ = 0;
  std::uint64_t prior_turnarounds_ = 0;
};

}  // namespace rlgc
