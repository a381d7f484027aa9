// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Estimators of the phase step at one dither turnaround (methods.md §4).
#include <array>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "rlgc/core/compensator/crossing.hpp"

namespace rlgc {

/// Most crossings one side of a joint fit uses (skip + fit).
inline constexpr int kMaxJointFitCrossings = 100;
/// Fewest fitted crossings a side the estimators accept. The joint fit's first pass has 6
/// unknowns and its second 7 (9 with the comparators' offsets, from 7 a side): with 4 a side
/// the second pass is left one crossing of redundancy and its steps err by tens of radians
/// (20 MHz, 28 cm: median |step| 16.7 rad; the model at fit 4 made the random walk 300× worse
/// at 100 MHz, 1000× at 20 MHz); 5 a side is the first window that helps at all.
inline constexpr int kMinJointFitCrossings = 5;

enum class EstimatorKind { none, paper, joint, model };

std::optional<EstimatorKind> parse_estimator(std::string_view name);
std::string_view to_string(EstimatorKind kind);

struct EstimatorSettings {
  /// The documented default: the Fresnel model, which learns Ω_L and β online.
  EstimatorKind kind = EstimatorKind::model;
  /// paper: crossings per side for the independent quadratic fits (3 or 4, eqs. 7–9).
  int paper_points = 4;
  /// paper: use only the zero crossings of sin ψ (ψ = nπ, the A channel), as the paper does;
  /// false uses every quadrature crossing.
  bool paper_zero_crossings_only = true;
  /// joint/model: skip the `skip` crossings nearest the turnaround on each side, fit `fit`.
  /// Since the ripple terms are the exact first-order response near the vertex, the crossing
  /// nearest it is the best measured and a longer lever arm pins the odd motion term the step
  /// is confused with: skip 0, fit 12 beats skip 1, fit 10 on every case measured (against the
  /// truth without the lock-in ripple and with the bank's harmonic floor; before the floor,
  /// clean gyros with a wide lock-in band had seemed to need skip 1). Fit 16 gains up to 45 %
  /// more on some (the default gyro 569× → 824×), loses on others (15 cm, the 1 ps tagger)
  /// and costs the three-gyro replay ≈ 11 % of its rate; calibration
  /// sweeps skip 0–4 and fit 5–24 per gyro (docs/compensator.md, "The fit window").
  int skip = 0;
  int fit = 12;
  /// model: forgetting factor of the recursive least squares that learns Ω_L and β
  /// (memory ≈ 1/(1 − λ) turnarounds).
  double forgetting = 0.9995;
  /// model: turnarounds the RLS must have seen before its prediction is used; until then the
  /// joint estimate is applied.
  int model_warmup = 200;
  /// model: harmonics of the lock-in term the model carries (1: the first-order term only).
  int harmonics = 3;
  /// model: follow drifting lock-in constants with a bank of memories (the longest
  /// 1/(1 − forgetting)) and trends, the best recent predictor applying; false: one memory.
  bool adaptive_memory = true;
  /// model: compare the predictions with the fitted steps and blend or fall back when they
  /// disagree beyond the fits' noise (step_corrector.hpp).
  bool consistency_check = true;

  /// Empty if usable, else the reason naming the setting.
  [[nodiscard]] std::string validate() const;
  /// Crossings needed on each side of a turnaround.
  [[nodiscard]] int window() const;
};

/// The crossings around one turnaround, in time order on each side. Phases are relative to
/// the reversal level; times are relative to t_ref, the midpoint between the last crossing
/// before and the first after.
struct TurnaroundWindow {
  double t_ref_s = 0.0;
  double phase_ref_rad = 0.0;  ///< absolute phase of the reversal level
  std::span<const Crossing> before;  ///< nearest crossing last
  std::span<const Crossing> after;   ///< nearest crossing first
  double phase_step_rad = 0.0;       ///< π/2 (quadrature) or π (single channel)
  double dither_omega_rad_per_s = 0.0;  ///< 2π·f_d; 0 = unknown (joint then fits s⁴)
  /// Quadrature only: how far B's levels lie from a quarter fringe off A's, q for B ∝
  /// cos(ψ + q) (LevelPattern::quadrature_error_rad; 0: none known). The joint fit puts B's
  /// crossings at level·step − q/2 and A's at + q/2: its offset unknowns take A's and B's
  /// offsets, not this. The paper's fit, as the paper, does not.
  double quadrature_error_rad = 0.0;
};

/// What a fit says about a turnaround.
struct StepFit {
  bool ok = false;
  double step_rad = 0.0;           ///< ψ_after − ψ_before extrapolated/interpolated to t_ref
  double vertex_phase_rad = 0.0;   ///< absolute ψ at the vertex (mid-step)
  double curvature_rad_per_s2 = 0.0;
  bool phase_minimum = false;
  /// The step's variance from the fit's own residuals (σ²·(AᵀWA)⁻¹ of the step; joint fit
  /// only, and only with more crossings than unknowns); NaN when unknown.
  double step_var_rad2 = std::numeric_limits<double>::quiet_NaN();
};

/// eqs. 7–9: independent quadratics through the `points` nearest crossings on each side,
/// both evaluated at t_ref; with `zero_crossings_only`, only crossings at ψ = nπ count.
StepFit fit_paper(const TurnaroundWindow& w, int points, bool zero_crossings_only = false);

/// One weighted least-squares fit over both sides, ψ = c0 + c1·s + c2·D(s) + c3·s³ + Δ·H(s),
/// where D(s) = (1 − cos ωs)/ω² is the sinusoidal dither's own even shape (s²/2 − ω²s⁴/24 + …)
/// and s³ takes the amplitude change; without ω, D is replaced by s² and s⁴. Skip the `skip`
/// nearest crossings per side, use the next `fit`. Weights ∝ 1/ψ̇² (timing noise maps to
/// phase noise ∝ |ψ̇|), from a first unweighted pass.
/// `second_harmonic`: also fit a second lock-in harmonic's ripple (two more unknowns; the
/// compensator asks for it once its model has found that harmonic).
StepFit fit_joint(const TurnaroundWindow& w, int skip, int fit, bool second_harmonic = false);

namespace detail {
/// The sinusoidal dither's even shape and its derivatives at x = ωs, in forms that stay
/// exact as x → 0: (1 − cos x)/x², sin x / x, cos x (exposed for its test).
struct DitherShape {
  double one_minus_cos_over_x2;
  double sin_over_x;
  double cos_x;
};
DitherShape dither_shape(double x);
}  // namespace detail

/// The joint fit's per-crossing terms (basis, its derivatives, the level's phase) for one
/// turnaround, computed once for every window then fitted from them: calibration refits each
/// turnaround with every window of its grid, and these terms are most of a fit's cost.
/// solve(skip, fit) is fit_joint(w, skip, fit), bit for bit.
class JointFitTerms {
 public:
  /// The terms of the crossings `first` … `last` − 1 away from the turnaround on each side
  /// (0 = the nearest); a side with fewer crossings keeps those it has.
  void prepare(const TurnaroundWindow& w, int first, int last);
  /// The joint fit skipping the `skip` nearest crossings each side and using the next `fit`;
  /// not ok when the prepared crossings do not hold them.
  [[nodiscard]] StepFit solve(int skip, int fit, bool second_harmonic = false) const;
  /// solve(skip, f) for every f in [fit_lo, fit_hi] into out[f − fit_lo], sharing the first
  /// pass's sums: each side is summed from the skipped crossings outward, so every fit of one
  /// skip is a step of one accumulation.
  void solve_fits(int skip, int fit_lo, int fit_hi, std::span<StepFit> out, bool second_harmonic = false) const;

  /// One crossing's terms; the layout of `row` depends on the dither model (estimator.cpp).
  /// No member initialisers: prepare() sets every field of the terms it holds, and a
  /// JointFitTerms on the stack (one per fit_joint) would otherwise write 200 terms' worth
  /// of zeros first (1 410 → 1 290 ns a fit, BM_JointFit).
  struct Term {
    Eigen::Matrix<double, 12, 1> row;
    Eigen::Matrix<double, 5, 1> d1;  ///< d/ds of the motion basis
    Eigen::Matrix<double, 5, 1> d2;  ///< d²/ds²
    double y;                        ///< phase relative to the reversal level
    double cos_psi;
    double sin_psi;
    double cos_2psi;  ///< the second harmonic's ripple pattern at the level
    double sin_2psi;
  };

 private:
  template <bool Shaped>
  void prepare_model(const TurnaroundWindow& w);
  template <bool Shaped, bool SecondHarmonic>
  void solve_model(int skip, int fit_lo, int fit_hi, std::span<StepFit> out) const;

  double phase_ref_rad_ = 0.0;
  bool shaped_ = false;
  int first_ = 0;
  int n_before_ = 0;  ///< terms held on each side, from distance first_
  int n_after_ = 0;
  /// Indexed by distance from the turnaround less first_ (nearest first on both sides).
  std::array<Term, kMaxJointFitCrossings> before_;
  std::array<Term, kMaxJointFitCrossings> after_;
};

}  // namespace rlgc
