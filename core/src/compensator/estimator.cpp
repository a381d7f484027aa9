// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/estimator.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Dense>

#include "rlgc/core/compensator/fresnel.hpp"
#include "rlgc/core/compensator/lockin_model.hpp"
#include "rlgc/core/compensator/quadratic_moments.hpp"
#include "rlgc/core/fixed_cholesky.hpp"
#include "rlgc/core/units.hpp"

// always_inline on a lambda's call operator: GCC takes the standard spelling after the
// parameters (and ignores the GNU one there: the joint fit 1.03 → 1.20 µs a turnaround);
// Clang reads the standard one as the lambda's type's and warns, and takes the GNU one.
#if defined(__clang__)
#define RLGC_LAMBDA_ALWAYS_INLINE __attribute__((always_inline))
#else
#define RLGC_LAMBDA_ALWAYS_INLINE [[gnu::always_inline]]
#endif

namespace rlgc {
namespace {

/// Fit times are scaled to this unit so the normal equations stay well conditioned.
constexpr double kTimeUnit_s = 1e-4;
/// The second pass weights a crossing by 1/ψ̇² from the first; a rate below this (rad per
/// time unit, squared) is taken as this, so that one crossing cannot dominate.
constexpr double kMinRateSquared = 1e-6;
/// Crossings beyond the unknowns a fit needs before it also fits the comparators' offsets
/// and the free s⁴.
constexpr int kOffsetRedundancy = 4;
/// A Gaussian prior on the comparators' offsets, σ = 0.01 rad (an offset of 1 % of the
/// amplitude), added to the second pass as s²/τ² on their diagonal, s² the fit's own weighted
/// residual variance. Where the card's timing is the noise s² is tiny and the offsets are
/// fitted freely (clean comparators and offsets of 5 %: figures unchanged or better); where
/// detector noise is, each turnaround's offsets are mostly noise and the prior holds them
/// near zero (3 % noise with 5 % hysteresis, 30 s: 3.01× fitted freely, 4.43× with the prior,
/// 4.62× before the offsets were fitted at all).
constexpr double kOffsetPrior_rad = 0.01;
/// Below this |x| (the Fresnel integral's argument, x² ≈ 2/π of the phase from the vertex)
/// a crossing's ripple terms are the first-order response alone; beyond it the asymptotic
/// ripple at the crossing's own rate plus the response's difference from it. The asymptotic
/// form diverges at the vertex, and so close its rate and the parabola's differ most.
constexpr double kFresnelExactBelow = kFresnelTailMin;
/// A fit of a turnaround needs a curvature; flatter than this is not a dither turnaround.
constexpr double kMinCurvature_rad_per_s2 = 1.0;

double rel_phase(const TurnaroundWindow& w, const Crossing& c) {
  return static_cast<double>(c.level) * w.phase_step_rad - w.phase_ref_rad;
}

/// The joint fit's: B's crossings moved against A's by the window's quadrature error
/// (docs/compensator.md, "The level pattern"); levels 0 and 2 of a fringe are A's.
double fit_phase(const TurnaroundWindow& w, const Crossing& c, bool quarter_levels) {
  if (!quarter_levels) return rel_phase(w, c);
  const double half_q = 0.5 * w.quadrature_error_rad;
  return rel_phase(w, c) + (level_in_fringe(c.level, 4) % 2 == 0 ? half_q : -half_q);
}

/// Least-squares quadratic through points, returns (b0, b1, b2) in scaled time.
std::optional<Eigen::Vector3d> quadratic(std::span<const Crossing> pts, const TurnaroundWindow& w) {
  if (pts.size() < 3) return std::nullopt;
  QuadraticMoments m;
  for (const Crossing& c : pts) m.add((c.time_s - w.t_ref_s) / kTimeUnit_s, rel_phase(w, c));
  return m.solve();
}

StepFit vertex_from(double c0, double c1, double c2, double step, double phase_ref_rad) {
  StepFit f;
  const double curvature = 2.0 * c2 / (kTimeUnit_s * kTimeUnit_s);
  if (!(std::abs(curvature) > kMinCurvature_rad_per_s2) || !std::isfinite(step)) return f;
  f.ok = true;
  f.step_rad = step;
  f.curvature_rad_per_s2 = std::abs(curvature);
  f.phase_minimum = c2 > 0.0;
  // Vertex of the before-side parabola, moved up by half the step: the phase at the vertex.
  f.vertex_phase_rad = phase_ref_rad + c0 - c1 * c1 / (4.0 * c2) + 0.5 * step;
  return f;
}

}  // namespace

std::optional<EstimatorKind> parse_estimator(std::string_view name) {
  if (name == "none") return EstimatorKind::none;
  if (name == "paper") return EstimatorKind::paper;
  if (name == "joint") return EstimatorKind::joint;
  if (name == "model") return EstimatorKind::model;
  return std::nullopt;
}

std::string_view to_string(EstimatorKind kind) {
  switch (kind) {
    case EstimatorKind::none: return "none";
    case EstimatorKind::paper: return "paper";
    case EstimatorKind::joint: return "joint";
    case EstimatorKind::model: return "model";
  }
  return "?";
}

std::string EstimatorSettings::validate() const {
  if (paper_points < 3 || paper_points > 8) {
    return "paper-points must be 3..8 (a quadratic needs at least 3 crossings per side)";
  }
  if (skip < 0) return "skip must be >= 0 crossings";
  if (fit < kMinJointFitCrossings) {
    return "fit must be >= " + std::to_string(kMinJointFitCrossings) +
           " crossings per side (the joint fit has 7 unknowns: fewer leave it nearly determined)";
  }
  if (skip + fit > kMaxJointFitCrossings) return "skip + fit must be <= 100 crossings per side";
  if (!(forgetting > 0.9 && forgetting <= 1.0)) return "forgetting must be in (0.9, 1]";
  if (model_warmup < 0) return "model-warmup must be >= 0";
  if (harmonics < 1 || harmonics > kMaxLockinHarmonics) {
    return "harmonics must be 1.." + std::to_string(kMaxLockinHarmonics) + " (1: the first-order lock-in term only)";
  }
  return {};
}

int EstimatorSettings::window() const {
  // Zero crossings of sin ψ are every other quadrature crossing.
  const int paper_window = paper_zero_crossings_only ? 2 * paper_points : paper_points;
  return std::max(paper_window, skip + fit);
}

StepFit fit_paper(const TurnaroundWindow& w, int points, bool zero_crossings_only) {
  const auto n = static_cast<std::size_t>(points);
  // Levels are multiples of the phase step; a zero crossing of sin ψ is a multiple of π.
  const auto per_pi = static_cast<std::int64_t>(std::lround(kPi / w.phase_step_rad));
  auto usable = [&](const Crossing& c) {
    return !zero_crossings_only || per_pi <= 1 || c.level % per_pi == 0;
  };
  std::array<Crossing, 16> before{};
  std::array<Crossing, 16> after{};
  if (n > before.size()) return {};
  std::size_t nb = 0;
  for (auto it = w.before.rbegin(); it != w.before.rend() && nb < n; ++it) {
    if (usable(*it)) before[n - 1 - nb++] = *it;  // keep time order, nearest last
  }
  std::size_t na = 0;
  for (auto it = w.after.begin(); it != w.after.end() && na < n; ++it) {
    if (usable(*it)) after[na++] = *it;
  }
  if (nb < n || na < n) return {};
  const auto b = quadratic(std::span<const Crossing>(before.data(), n), w);
  const auto a = quadratic(std::span<const Crossing>(after.data(), n), w);
  if (!b || !a) return {};
  // Eq. 9: Δψ = ψ_a(t_ref) − ψ_b(t_ref); the vertex from the mean parabola.
  const Eigen::Vector3d mean = 0.5 * (*a + *b);
  const double step = (*a)(0) - (*b)(0);
  return vertex_from(mean(0) - 0.5 * step, mean(1), mean(2), step, w.phase_ref_rad);
}

namespace {

/// Beyond this |ωs| the dither shape is taken from std::cos and std::sin; within it from
/// their Taylor series, which at |x| ≤ 1 are exact to rounding with terms up to x¹⁶ (the
/// first one left out is below 1/18! ≈ 1.6e-16) and cost a tenth of a sincos — a sweep
/// evaluates the shape at every crossing of every window it refits.
constexpr double kShapeSeriesMax = 1.0;
constexpr int kShapeSeriesTerms = 9;

constexpr std::array<double, kShapeSeriesTerms> series(int offset) {
  // c_k = (−1)^k / (2k + offset)!
  std::array<double, kShapeSeriesTerms> c{};
  for (int k = 0; k < kShapeSeriesTerms; ++k) {
    double f = 1.0;
    for (int i = 2; i <= 2 * k + offset; ++i) f *= i;
    c[static_cast<std::size_t>(k)] = (k % 2 == 0 ? 1.0 : -1.0) / f;
  }
  return c;
}

/// ata += weight·row·rowᵀ on the lower triangle only, the part FixedCholesky reads: half the
/// work of the full outer product, in loops of constant length the compiler unrolls
/// (rankUpdate takes a generic path).
template <int N, typename Matrix, typename Vector>
void add_lower_outer(Matrix& ata, const Vector& row, double weight) {
  for (int j = 0; j < N; ++j) {
    const double wj = weight * row(j);
    for (int i = j; i < N; ++i) ata(i, j) += wj * row(i);
  }
}

/// The joint fit's unknowns, laid out for one dither model:
///  0 … motion−1  the shared motion: 1, s, the even shape, the amplitude's change (2·s·D(s),
///      s³ when ω is unknown: see prepare_model) — a
///      sinusoidal dither is not a parabola over ±10 crossings (its s⁴ term reaches ≈ 0.1
///      rad there), so the even part is the dither's own shape D(s) = (1 − cos ωs)/ω² (s²
///      when ω is unknown), plus a free s⁴ for what is not sinusoidal in it (a stiffening
///      flexure's third harmonic; an even term barely touches the odd step's variance);
///  motion        Δ, the step;
///  motion+1, +2  two lock-in ripple terms (second pass only). Away from the vertex the
///      lock-in leaves φ = ε·[cos(ψ+β)/ψ̇ + sin(ψ+β)·ψ̈/ψ̇³] at every crossing; the crossings
///      sit at fixed levels, so that ripple aliases into a pattern that biases the step by up
///      to 2× unless it is fitted. It is linear in (ε cos β, ε sin β).
///  motion+3, +4  the same for a second harmonic of the lock-in, ε₂·[cos(2ψ+β₂)/(2ψ̇) +
///      sin(2ψ+β₂)·ψ̈/(4ψ̇³)]: at quarter levels it alternates from crossing to crossing, a
///      pattern the first harmonic's terms cannot take (a third harmonic's can: 3kπ/2 is
///      −kπ/2 mod 2π).
///  last two      the comparators' offsets: a comparator that switches at a level o instead
///      of 0 moves each of its crossings by asin(o) in phase, + at one of its two levels and −
///      at the other, whatever the direction of travel: a fixed pattern δ_A·cos ψ_k + δ_B·sin ψ_k
///      over the levels. It is the same on both sides of the turnaround, so it barely touches
///      the step's variance, but unfitted, offsets of 0.05 and −0.03 left the model at 3.2×.
template <bool Shaped, bool SecondHarmonic>
struct JointLayout {
  static constexpr int kMotion = 5;
  static constexpr int kQuartic = 4;  ///< the motion's free s⁴
  static constexpr int kStep = kMotion;
  static constexpr int kFirst = kMotion + 1;   ///< unknowns of the first pass
  /// The comparators' offset pattern (cos ψ_k, sin ψ_k): the last two of the second pass.
  static constexpr int kOffset = kMotion + 3 + (SecondHarmonic ? 2 : 0);
  static constexpr int kSecond = kOffset + 2;  ///< of the second
};

}  // namespace

namespace detail {

DitherShape dither_shape(double x) {
  if (std::abs(x) > kShapeSeriesMax) {
    const double c = std::cos(x);
    return {(1.0 - c) / (x * x), std::sin(x) / x, c};
  }
  static constexpr auto kCos = series(0);
  static constexpr auto kSinc = series(1);
  static constexpr auto kVersine = series(2);
  const double x2 = x * x;
  double c = kCos.back();
  double sc = kSinc.back();
  double v = kVersine.back();
  for (int k = kShapeSeriesTerms - 2; k >= 0; --k) {
    const auto i = static_cast<std::size_t>(k);
    c = c * x2 + kCos[i];
    sc = sc * x2 + kSinc[i];
    v = v * x2 + kVersine[i];
  }
  return {v, sc, c};
}

}  // namespace detail

namespace {

/// The lock-in's exact first-order response near a turnaround's vertex, for the joint fit's
/// ripple terms (docs/compensator.md, "Estimators", joint). The motion near the vertex is
/// the parabola ψ_v + (a/2)·u², u = s − s_v; the response to −ε·sin(ψ + β) is then
/// −ε·Im[exp(i(ψ_v + β))·E(u)] with E(u) = ∫ exp(i·a·u'²/2) du' from far before: a Fresnel
/// integral. The asymptotic terms (cos ψ/ψ̇ + sin ψ·ψ̈/ψ̇³) are its first two terms of
/// integration by parts, several per cent wrong at the crossings nearest the vertex; this
/// adds the difference (below kFresnelExactBelow it replaces them). Plain doubles: a
/// std::complex product is a NaN-checking libgcc call.
class FresnelVertex {
 public:
  FresnelVertex() = default;
  /// From the before side's motion c0 + c1·s + hc·s² (time units) and the phases' reference,
  /// for the lock-in's harmonic n (its terms' phase is n·ψ: the parabola's curvature n·a).
  FresnelVertex(double c0, double c1, double hc, double phase_ref_rad, int harmonic = 1)
      : ok_(true),
        s_vertex_(-c1 / (2.0 * hc)),
        sigma_(hc > 0.0 ? 1.0 : -1.0),
        x_per_u_(std::sqrt(std::abs(2.0 * hc * harmonic) / kPi)),
        e_scale_(std::sqrt(kPi / std::abs(2.0 * hc * harmonic))) {
    const double psi_vertex = harmonic * (phase_ref_rad + c0 - c1 * c1 / (4.0 * hc));
    rot_c_ = std::cos(psi_vertex);
    rot_s_ = std::sin(psi_vertex);
  }

  /// Corrects the (ε cos β, ε sin β) terms of a crossing at time s on the side `after` (0 or
  /// 1, its step column).
  void correct(double s, double after, double& cos_term, double& sin_term) const {
    if (!ok_) return;
    const double u = s - s_vertex_;
    const double x = u * x_per_u_;
    if (!(std::abs(x) < kFresnelTableMax)) return;
    if (std::abs(x) < kFresnelExactBelow) {
      // So close to the vertex the asymptotic form diverges: the response alone, less the
      // step the crossing's side carries.
      const FresnelValue fv = fresnel_value(x);
      const double e_re = e_scale_ * (fv.integral.real() + 0.5 - after);
      const double e_im = e_scale_ * sigma_ * (fv.integral.imag() + 0.5 - after);
      cos_term = -(rot_c_ * e_im + rot_s_ * e_re);
      sin_term = -(rot_c_ * e_re - rot_s_ * e_im);
      return;
    }
    // The response less its step and its asymptotic ripple, what the asymptotic terms miss:
    // −sign(u)·√(π/|a|)·exp(iσπx²/2)·(Δg + iσ·Δf) (fresnel.hpp; a < 0 is the conjugate).
    const FresnelTail tail = fresnel_tail(x);
    const double k = u > 0.0 ? -e_scale_ : e_scale_;
    const double pc = tail.phasor.real();
    const double ps = sigma_ * tail.phasor.imag();
    const double df = sigma_ * tail.df;
    const double d_re = k * (pc * tail.dg - ps * df);
    const double d_im = k * (pc * df + ps * tail.dg);
    cos_term -= rot_c_ * d_im + rot_s_ * d_re;
    sin_term -= rot_c_ * d_re - rot_s_ * d_im;
  }

 private:
  bool ok_ = false;
  double s_vertex_ = 0.0;
  double sigma_ = 1.0;
  double x_per_u_ = 0.0;
  double e_scale_ = 0.0;
  double rot_c_ = 1.0;
  double rot_s_ = 0.0;
};

}  // namespace

template <bool Shaped>
void JointFitTerms::prepare_model(const TurnaroundWindow& w) {
  using L = JointLayout<Shaped, false>;
  const double omega_u = w.dither_omega_rad_per_s * kTimeUnit_s;  // per time unit
  const bool quarter_levels = w.phase_step_rad == kPi / 2.0;
  auto term = [&](const Crossing& c, double h, Term& t) {
    const double s = (c.time_s - w.t_ref_s) / kTimeUnit_s;
    t.row.setZero();
    t.d1.setZero();
    t.d2.setZero();
    t.row(0) = 1.0;
    t.row(1) = s;
    t.d1(1) = 1.0;
    if constexpr (Shaped) {
      const detail::DitherShape d = detail::dither_shape(omega_u * s);
      const double shape = s * s * d.one_minus_cos_over_x2;  // D(s)
      const double shape_d1 = s * d.sin_over_x;
      t.row(2) = shape;
      t.d1(2) = shape_d1;
      t.d2(2) = d.cos_x;
      // The amplitude's change: a dither angle A(s)·cos ωs/ω whose amplitude moves by A'·s
      // over the window adds A'·s·cos ωs, odd, = A'·(s − ω²·s·D(s)). So the odd term is
      // 2·s·D(s) (s³ at the vertex, and s is already a term): s³ alone left its s⁵ part,
      // ≈ 4e-4 rad at the window's ends with 5 % amplitude noise per cycle, and biased each
      // step by ≈ 2e-4 rad, 4× what the fit's residuals claimed on a time tagger.
      t.row(3) = 2.0 * s * shape;
      t.d1(3) = 2.0 * (shape + s * shape_d1);
      t.d2(3) = 2.0 * (2.0 * shape_d1 + s * d.cos_x);
    } else {
      t.row(2) = s * s;
      t.d1(2) = 2.0 * s;
      t.d2(2) = 2.0;
      t.row(3) = s * s * s;
      t.d1(3) = 3.0 * s * s;
      t.d2(3) = 6.0 * s;
    }
    t.row(L::kQuartic) = s * s * s * s;
    t.d1(L::kQuartic) = 4.0 * s * s * s;
    t.d2(L::kQuartic) = 12.0 * s * s;
    t.row(L::kStep) = h;
    t.y = fit_phase(w, c, quarter_levels);
    if (quarter_levels) {
      // ψ = level·π/2 exactly: its cosine and sine are 1, 0, −1, 0 by level mod 4.
      static constexpr std::array<double, 4> kCos{1.0, 0.0, -1.0, 0.0};
      static constexpr std::array<double, 4> kSin{0.0, 1.0, 0.0, -1.0};
      const auto q = static_cast<std::size_t>(((c.level % 4) + 4) % 4);
      t.cos_psi = kCos[q];
      t.sin_psi = kSin[q];
    } else {
      const double psi = static_cast<double>(c.level) * w.phase_step_rad;
      t.cos_psi = std::cos(psi);
      t.sin_psi = std::sin(psi);
    }
    t.cos_2psi = t.cos_psi * t.cos_psi - t.sin_psi * t.sin_psi;
    t.sin_2psi = 2.0 * t.sin_psi * t.cos_psi;
  };
  for (int k = 0; k < n_before_; ++k) {
    term(w.before[w.before.size() - 1 - static_cast<std::size_t>(first_ + k)], 0.0, before_[static_cast<std::size_t>(k)]);
  }
  for (int k = 0; k < n_after_; ++k) {
    term(w.after[static_cast<std::size_t>(first_ + k)], 1.0, after_[static_cast<std::size_t>(k)]);
  }
}

void JointFitTerms::prepare(const TurnaroundWindow& w, int first, int last) {
  phase_ref_rad_ = w.phase_ref_rad;
  shaped_ = w.dither_omega_rad_per_s > 0.0;
  first_ = std::max(first, 0);
  last = std::min(last, first_ + kMaxJointFitCrossings);
  auto held = [&](std::size_t size) { return std::clamp(static_cast<int>(size) - first_, 0, std::max(last - first_, 0)); };
  n_before_ = held(w.before.size());
  n_after_ = held(w.after.size());
  if (shaped_) {
    prepare_model<true>(w);
  } else {
    prepare_model<false>(w);
  }
}

template <bool Shaped, bool SecondHarmonic>
void JointFitTerms::solve_model(int skip, int fit_lo, int fit_hi, std::span<StepFit> out) const {
  using L = JointLayout<Shaped, SecondHarmonic>;
  using Row = Eigen::Matrix<double, L::kSecond, 1>;
  using Motion = Eigen::Matrix<double, L::kMotion, 1>;
  using First = Eigen::Matrix<double, L::kFirst, L::kFirst>;
  using FirstRhs = Eigen::Matrix<double, L::kFirst, 1>;
  using Columns = Eigen::Matrix<double, Eigen::Dynamic, L::kSecond, Eigen::ColMajor, 2 * kMaxJointFitCrossings, L::kSecond>;
  using Column = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, 2 * kMaxJointFitCrossings, 1>;
  // Pass 1 (unweighted, motion and step) sums each side from the skipped crossings outward,
  // so the sums of every fit of one skip are the steps of one accumulation.
  First before = First::Zero();
  First after = First::Zero();
  FirstRhs before_rhs = FirstRhs::Zero();
  FirstRhs after_rhs = FirstRhs::Zero();
  for (int fit = 1; fit <= fit_hi; ++fit) {
    const auto k = static_cast<std::size_t>(skip + fit - 1 - first_);
    add_lower_outer<L::kFirst>(before, before_[k].row, 1.0);
    before_rhs += before_[k].y * before_[k].row.template head<L::kFirst>();
    add_lower_outer<L::kFirst>(after, after_[k].row, 1.0);
    after_rhs += after_[k].y * after_[k].row.template head<L::kFirst>();
    if (fit < fit_lo) continue;
    StepFit& result = out[static_cast<std::size_t>(fit - fit_lo)];
    result = {};
    const FixedCholesky<L::kFirst> first(before + after);
    if (!first.ok()) continue;
    const FirstRhs p1 = first.solve(before_rhs + after_rhs);
    if (!p1.allFinite()) continue;
    const Motion motion1 = p1.template head<L::kMotion>();

    // Pass 2: weighted 1/ψ̇² from the first pass (timing noise maps to phase noise ∝ |ψ̇|),
    // with the lock-in ripple at the first pass's rate and acceleration.
    // The offsets' two unknowns and the free s⁴ only where they leave the fit some
    // redundancy: a window of a few crossings (calibration sweeps from 5 a side) keeps the
    // fit it had without them (with them, 4 a side was exactly determined and 600× worse
    // than no correction at 20 MHz).
    const bool offsets = 2 * fit >= L::kSecond + kOffsetRedundancy;
    // The window's rows, one per crossing, and the same weighted: the normal equations are
    // then dot products of their columns (contiguous, so they run in SIMD pairs), where a
    // rank-one update per crossing ran scalar over short triangle rows.
    const int rows = 2 * fit;
    Columns rt(rows, L::kSecond);
    Columns wt(rows, L::kSecond);
    Column ys(rows);
    Column wys(rows);
    int next_row = 0;
    // The vertex of the first pass's motion, for the lock-in's exact response near it.
    const double hc1 = Shaped ? 0.5 * p1(2) : p1(2);
    const bool fresnel_ok = std::abs(hc1) > 0.0;
    const FresnelVertex vertex = fresnel_ok ? FresnelVertex(p1(0), p1(1), hc1, phase_ref_rad_) : FresnelVertex{};
    FresnelVertex vertex2;
    if constexpr (SecondHarmonic) {
      if (fresnel_ok) vertex2 = FresnelVertex(p1(0), p1(1), hc1, phase_ref_rad_, 2);
    }
    auto add = [&](const Term& t) RLGC_LAMBDA_ALWAYS_INLINE {
      const double rate = t.d1.template head<L::kMotion>().dot(motion1);   // rad per time unit
      const double accel = t.d2.template head<L::kMotion>().dot(motion1);  // rad per time unit²
      const double inv_rate = 1.0 / rate;
      // 1/ψ̇², bounded where the first pass puts the rate near zero (one division, not two).
      const double weight = rate * rate >= kMinRateSquared ? inv_rate * inv_rate : 1.0 / kMinRateSquared;
      const double curv = accel * inv_rate * inv_rate * inv_rate;
      Row row = t.row.template head<L::kSecond>();
      // In units where ε is per time unit: the coefficients are (ε cos β, ε sin β).
      row(L::kMotion + 1) = t.cos_psi * inv_rate + t.sin_psi * curv;
      row(L::kMotion + 2) = -t.sin_psi * inv_rate + t.cos_psi * curv;
      vertex.correct(t.row(1), t.row(L::kStep), row(L::kMotion + 1), row(L::kMotion + 2));
      if constexpr (SecondHarmonic) {
        row(L::kMotion + 3) = 0.5 * t.cos_2psi * inv_rate + 0.25 * t.sin_2psi * curv;
        row(L::kMotion + 4) = -0.5 * t.sin_2psi * inv_rate + 0.25 * t.cos_2psi * curv;
        vertex2.correct(t.row(1), t.row(L::kStep), row(L::kMotion + 3), row(L::kMotion + 4));
      }
      row(L::kOffset) = offsets ? t.cos_psi : 0.0;
      row(L::kOffset + 1) = offsets ? t.sin_psi : 0.0;
      if (!offsets) row(L::kQuartic) = 0.0;
      rt.row(next_row) = row.transpose();
      wt.row(next_row) = weight * row.transpose();
      ys(next_row) = t.y;
      wys(next_row) = weight * t.y;
      ++next_row;
    };
    for (int d = skip; d < skip + fit; ++d) {
      const auto j = static_cast<std::size_t>(d - first_);
      add(before_[j]);
      add(after_[j]);
    }
    // Both triangles set (the solve reads the lower): cheaper than zeroing the matrix first.
    Eigen::Matrix<double, L::kSecond, L::kSecond> ata2;
    Row aty2;
    for (int j = 0; j < L::kSecond; ++j) {
      for (int i = j; i < L::kSecond; ++i) ata2(j, i) = ata2(i, j) = wt.col(i).dot(rt.col(j));
      aty2(j) = rt.col(j).dot(wys);
    }
    const double wyy = wys.dot(ys);
    // A second pass that fails keeps the first pass's estimate.
    Row p = Row::Zero();
    p.template head<L::kFirst>() = p1;
    double step_var = std::numeric_limits<double>::quiet_NaN();
    // One comparator only (levels kπ): sin ψ_k is 0 at every crossing, and its unknown with it
    // (and the offsets' and s⁴'s, where the window is too short to fit them).
    for (int o = 0; o < L::kSecond; ++o) {
      if (ata2(o, o) == 0.0) ata2(o, o) = 1.0;
    }
    // The weighted residual variance of a solution q (Σw·y² − q·Aᵀw·y, the normal equations'
    // identity, over the degrees of freedom); the unknowns the window fits set `dof`.
    const int dof = 2 * fit - (offsets ? L::kSecond : L::kOffset - 1);
    auto residual_variance = [&](const Row& q) { return std::max(wyy - q.dot(aty2), 0.0) / static_cast<double>(dof); };
    FixedCholesky<L::kSecond> second(ata2);
    if (offsets && second.ok()) {
      // The offsets' prior: the fit's own residual variance s² over τ² on their diagonal.
      const Row p0 = second.solve(aty2);
      if (p0.allFinite() && dof > 0) {
        const double prior = residual_variance(p0) / (kOffsetPrior_rad * kOffsetPrior_rad);
        ata2(L::kOffset, L::kOffset) += prior;
        ata2(L::kOffset + 1, L::kOffset + 1) += prior;
        second.recompute_trailing(ata2, L::kOffset);  // only the offsets' diagonal moved
      }
    }
    if (second.ok()) {
      const Row p2 = second.solve(aty2);
      if (p2.allFinite()) {
        p = p2;
        // σ² from the weighted residuals times the step's diagonal of (AᵀWA)⁻¹.
        if (dof > 0) {
          Row e = Row::Zero();
          e(L::kStep) = 1.0;
          step_var = residual_variance(p) * second.inverse_quadratic(e);
        }
      }
    }
    // Near s = 0 the motion is c0 + c1·s + (curvature/2)·s²; D(s) ≈ s²/2.
    const double half_curvature = Shaped ? 0.5 * p(2) : p(2);
    result = vertex_from(p(0), p(1), half_curvature, p(L::kStep), phase_ref_rad_);
    result.step_var_rad2 = step_var;
  }
}

void JointFitTerms::solve_fits(int skip, int fit_lo, int fit_hi, std::span<StepFit> out,
                               bool second_harmonic) const {
  const int n = fit_hi - fit_lo + 1;
  if (n <= 0 || out.size() < static_cast<std::size_t>(n)) return;
  std::fill_n(out.begin(), n, StepFit{});
  // Only the fits the prepared crossings hold (and at least one crossing a side).
  const int lo = std::max(fit_lo, 1);
  const int hi = std::min(fit_hi, first_ + std::min(n_before_, n_after_) - skip);
  if (skip < first_ || hi < lo) return;
  const auto rest = out.subspan(static_cast<std::size_t>(lo - fit_lo));
  if (shaped_) {
    second_harmonic ? solve_model<true, true>(skip, lo, hi, rest) : solve_model<true, false>(skip, lo, hi, rest);
  } else {
    second_harmonic ? solve_model<false, true>(skip, lo, hi, rest) : solve_model<false, false>(skip, lo, hi, rest);
  }
}

StepFit JointFitTerms::solve(int skip, int fit, bool second_harmonic) const {
  StepFit f;
  solve_fits(skip, fit, fit, std::span<StepFit>(&f, 1), second_harmonic);
  return f;
}

StepFit fit_joint(const TurnaroundWindow& w, int skip, int fit, bool second_harmonic) {
  const auto need = static_cast<std::size_t>(skip + fit);
  if (w.before.size() < need || w.after.size() < need) return {};
  // Per call on the stack: a compensator fits one turnaround at a time.
  JointFitTerms terms;
  terms.prepare(w, skip, skip + fit);
  return terms.solve(skip, fit, second_harmonic);
}

}  // namespace rlgc
