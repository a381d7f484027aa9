// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/lockin_model.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include "rlgc/core/fixed_cholesky.hpp"
#include "rlgc/core/units.hpp"

namespace rlgc {
namespace {

/// A ridge of this fraction of each diagonal element guards the Cholesky factorisation of a
/// filter that has not seen every direction yet (a trend before two turnarounds); its bias,
/// ~1e-13 relative, is below what any figure shows.
constexpr double kRelativeRidge = 1e-13;
/// A solve whose Cholesky factor spans more than this ratio (squared) is not yet well posed:
/// the previous θ is kept (one vertex-phase direction only, say).
constexpr double kWellPosed = 1e-12;
/// Memory of the out-of-sample residual score that picks the predicting filter (turnarounds):
/// long enough that the joint fits' own noise averages out of the comparison, short enough to
/// switch within a second when a gyro starts to drift.
constexpr double kScoreMemory_turnarounds = 1000.0;
/// What a filter must gain per step of complexity (a shorter memory, a trend, harmonics)
/// over the longest first-order one to be chosen. The scores share the fits' noise, which is
/// most of them, and differ by far less than their own ±4.5 % sampling noise when the gyro is
/// steady; without the margin that noise alone picks short memories, which cost a 20 MHz
/// bench a fifth of its reduction (measured).
constexpr double kComplexityMargin = 0.03;
/// A harmonic the joint fits cannot tell from their own second-order bias is not predicted.
/// The fits model the lock-in's response near the vertex to first order; the second order
/// (ε², the pulling −ε²/(2ψ̇) and a term in 2ψ_v) biases each fitted step by a pattern in
/// the vertex phase whose second harmonic measured κ·δ²/(2π), δ the first-order step
/// amplitude, κ = 0.36–0.65 (1 ps tagger, 28 cm, Ω_L 0.025–0.2 deg/s, against the truth).
/// A harmonic filter learns that pattern as a lock-in harmonic (a single 3-harmonic filter:
/// h₂ = 0.003 on the tagger, 0.012 at Ω_L 0.2 deg/s, ≈ 0.56·δ²/(2π) in step amplitude each)
/// and its scores, taken against the same fits, prefer it: against the truth it cost the
/// tagger 1919× → 1314× and a clean Ω_L = 0.15 deg/s gyro 939× → 335×. So a filter's
/// harmonics must reach this many δ²/(2π) in step amplitude (1.8× what the bias teaches)
/// before it may predict; at the defaults that is harmonics above ≈ 0.5 % of Ω_L
/// (ε/√(π·a)). 0.75 let the clean wide-band gyro flicker into harmonics (817× against 939×).
constexpr double kHarmonicFloor = 1.0;
/// Turnarounds a bank learns before its scores choose (the longest memory predicts until then).
constexpr std::uint64_t kScoreWarmup_turnarounds = 100;
/// A bank's longest memory when λ = 1 (no forgetting): its shorter memories are fractions of it.
constexpr double kUnboundedMemory_turnarounds = 1e5;
/// The shortest memory a bank filter may have, and the shortest with a trend.
constexpr double kMinMemory_turnarounds = 16.0;
constexpr double kMinTrendMemory_turnarounds = 32.0;
/// A filter re-solves after 1/kSolveFraction of its memory has come in (its θ moves by about
/// that fraction of its noise meanwhile; a trend's prediction is extrapolated from its last
/// solve), and at least every kMaxSolveInterval turnarounds.
constexpr double kSolveFraction = 32.0;
constexpr double kMaxSolveInterval = 32.0;
/// A filter's sums are scaled back to a weight of 1 when a new turnaround's weight (1/λ per
/// turnaround) passes this: far from overflow, and rare (every ≈ 2300 turnarounds at the
/// shortest memory, 16).
constexpr double kRescaleWeight = 1e64;

double forgetting_for(double memory_turnarounds) { return 1.0 - 1.0 / memory_turnarounds; }

}  // namespace

template <int N, bool Trend>
LockinFilter<N, Trend>::LockinFilter(double forgetting, int solve_every)
    : lambda_(forgetting), solve_every_(std::max(solve_every, 1)) {}

template <int N, bool Trend>
Eigen::Matrix<double, N, 1> LockinFilter<N, Trend>::next_level() const {
  if constexpr (Trend) {
    // Solved `since_solve_` turnarounds ago, at the origin of then; the next turnaround is
    // since_solve_ + 1 trend steps on.
    return theta_.template head<N>() + static_cast<double>(since_solve_ + 1) * theta_.template tail<N>();
  } else {
    return theta_;
  }
}

template <int N, bool Trend>
double LockinFilter<N, Trend>::predict(const LockinRegressors& x) const {
  return next_level().dot(x.template head<N>());
}

template <int N, bool Trend>
void LockinFilter<N, Trend>::update(const LockinRegressors& x, double measured_step_rad) {
  // Forgetting by weighting each new turnaround 1/λ more than the last instead of scaling the
  // sums by λ at every turnaround: the solve is the same (it does not depend on a common
  // scale of info and moment), and the sums are scaled back before the weight overflows.
  weight_ /= lambda_;
  if (weight_ > kRescaleWeight) {
    info_ /= weight_;
    moment_ /= weight_;
    weight_ = 1.0;
  }
  const Eigen::Matrix<double, N, 1> own = x.template head<N>();
  const Eigen::Matrix<double, N, 1> weighted = weight_ * own;
  if constexpr (Trend) {
    // The turnaround's level is the origin's plus `lag_` trend steps: regressors [x, lag·x].
    // The origin moves on to the latest turnaround only when the filter solves (shift_origin).
    const auto lag = static_cast<double>(++lag_);
    const Eigen::Matrix<double, N, N> outer = weighted * own.transpose();
    const Eigen::Matrix<double, N, N> lagged = lag * outer;
    info_.template topLeftCorner<N, N>() += outer;
    info_.template topRightCorner<N, N>() += lagged;
    info_.template bottomLeftCorner<N, N>() += lagged;
    info_.template bottomRightCorner<N, N>() += (lag * lag) * outer;
    moment_.template head<N>() += measured_step_rad * weighted;
    moment_.template tail<N>() += (lag * measured_step_rad) * weighted;
  } else {
    info_.noalias() += weighted * own.transpose();
    moment_ += measured_step_rad * weighted;
  }
  // A filter's θ moves by ≈ 1/kSolveFraction of its noise while that share of the turnarounds
  // it rests on comes in: its memory once it is full, the turnarounds learned before. (At the
  // memory's interval from the start, the 2000-turnaround filter predicted nothing for its
  // first 32 turnarounds and stale steps for hundreds more; its score carried that for
  // thousands, so the bank predicted with short memories for the first ≈ 2500 turnarounds of
  // a steady gyro, and the consistency check blended that young model with the fits.)
  learned_ += 1.0;
  // Compared as a double before any conversion: learned_ grows for the whole session.
  const double young_every = std::floor(learned_ / kSolveFraction);
  const int due = young_every < solve_every_ ? std::max(1, static_cast<int>(young_every)) : solve_every_;
  if (++since_solve_ >= due) solve();
}

template <int N, bool Trend>
void LockinFilter<N, Trend>::shift_origin() {
  if constexpr (Trend) {
    if (lag_ == 0) return;
    // Move the state's time origin `lag_` turnarounds on (level += lag·trend). In information
    // form, with T = [[I, lag·I], [0, I]]: info ← T⁻ᵀ·info·T⁻¹, moment ← T⁻ᵀ·moment.
    const auto lag = static_cast<double>(lag_);
    const Eigen::Matrix<double, N, N> a = info_.template topLeftCorner<N, N>();
    const Eigen::Matrix<double, N, N> b = info_.template topRightCorner<N, N>();
    const Eigen::Matrix<double, N, N> shifted = b - lag * a;
    info_.template bottomRightCorner<N, N>() += (lag * lag) * a - lag * (b + b.transpose());
    info_.template topRightCorner<N, N>() = shifted;
    info_.template bottomLeftCorner<N, N>() = shifted.transpose();
    moment_.template tail<N>() -= lag * moment_.template head<N>();
    lag_ = 0;
  }
}

template <int N, bool Trend>
void LockinFilter<N, Trend>::solve() {
  shift_origin();
  Eigen::Matrix<double, kState, 1> ridge;
  double largest = 0.0;
  for (int i = 0; i < kState; ++i) {
    ridge(i) = kRelativeRidge * info_(i, i) + std::numeric_limits<double>::min();
    largest = std::max(largest, info_(i, i) + ridge(i));
  }
  const FixedCholesky<kState> llt(info_, ridge);
  if (!llt.ok()) return;
  if (!(llt.smallest_pivot() > kWellPosed * largest)) return;
  const Eigen::Matrix<double, kState, 1> t = llt.solve(moment_);
  if (!t.allFinite()) return;
  theta_ = t;
  since_solve_ = 0;
  solved_ = true;
}

template <int N, bool Trend>
void LockinFilter<N, Trend>::warm_start(const LockinRegressors& theta, const LockinRegressors& info) {
  info_.setZero();
  moment_.setZero();
  theta_.setZero();
  weight_ = 1.0;
  if constexpr (Trend) lag_ = 0;
  solved_ = false;
  info_.template topLeftCorner<N, N>().diagonal() = info.template head<N>();
  moment_.template head<N>() = info.template head<N>().cwiseProduct(theta.template head<N>());
  theta_.template head<N>() = theta.template head<N>();
  // A trend filter counts the prior's origin as one turnaround back (its trend is 0, so the
  // next level is the prior either way; the count sets when it first re-solves).
  since_solve_ = Trend ? -1 : 0;
}

template <int N, bool Trend>
LockinRegressors LockinFilter<N, Trend>::theta() const {
  return next_level();
}

template class LockinFilter<2, false>;
template class LockinFilter<4, false>;
template class LockinFilter<6, false>;
template class LockinFilter<2, true>;
template class LockinFilter<4, true>;
template class LockinFilter<6, true>;

LockinModel::AnyFilter LockinModel::make_filter(int unknowns, double forgetting, bool trend, int solve_every) {
  const double f = forgetting;
  const int e = solve_every;
  switch (unknowns) {
    case 2: return trend ? AnyFilter{LockinFilter<2, true>(f, e)} : AnyFilter{LockinFilter<2, false>(f, e)};
    case 4: return trend ? AnyFilter{LockinFilter<4, true>(f, e)} : AnyFilter{LockinFilter<4, false>(f, e)};
    default: return trend ? AnyFilter{LockinFilter<6, true>(f, e)} : AnyFilter{LockinFilter<6, false>(f, e)};
  }
}

LockinModel::LockinModel(double k_fringes_per_rad, double forgetting, LockinModelShape shape)
    : k_(k_fringes_per_rad), shape_(shape) {
  shape_.harmonics = std::clamp(shape_.harmonics, 1, kMaxLockinHarmonics);
  const int unknowns = 2 * shape_.harmonics;
  auto add = [this](int n, double lambda, bool trend) {
    // One filter alone is re-solved every turnaround (it is cheap); a bank's filters after
    // 1/kSolveFraction of their memory.
    const double memory = 1.0 / (1.0 - lambda);
    const int every = shape_.adaptive ? static_cast<int>(std::clamp(memory / kSolveFraction, 1.0, kMaxSolveInterval)) : 1;
    filters_.push_back(make_filter(n, lambda, trend, every));
  };
  add(unknowns, forgetting, false);
  complexity_.push_back(shape_.harmonics > 1 && shape_.adaptive ? 1.0 : 0.0);
  if (shape_.adaptive) {
    const double longest = forgetting < 1.0 ? 1.0 / (1.0 - forgetting) : kUnboundedMemory_turnarounds;
    // Fewer harmonics are less noisy where the gyro has none: the scores decide (the
    // first-order term's filters carry 2 unknowns of every harmonic's 2·H).
    std::vector<int> orders{shape_.harmonics};
    if (shape_.harmonics > 1) orders.push_back(1);
    for (const int h : orders) {
      const int n = 2 * h;
      const double extra = h > 1 ? 1.0 : 0.0;
      if (h != shape_.harmonics) {
        add(n, forgetting, false);
        complexity_.push_back(extra);
      }
      // Memories of ¼, 1/16 and 1/64 of the longest: one complexity step each.
      double step = 1.0;
      for (const double fraction : {0.25, 1.0 / 16.0, 1.0 / 64.0}) {
        add(n, forgetting_for(std::max(longest * fraction, kMinMemory_turnarounds)), false);
        complexity_.push_back(extra + step++);
      }
      step = 2.0;  // a trend is one step more than its memory
      for (const double fraction : {0.25, 1.0 / 16.0}) {
        add(n, forgetting_for(std::max(longest * fraction, kMinTrendMemory_turnarounds)), true);
        complexity_.push_back(extra + step++);
      }
    }
  }
  score_.assign(filters_.size(), 0.0);
  longest_memory_turnarounds_ = std::visit([](const auto& f) { return f.memory_turnarounds(); }, filters_.front());
}

std::array<double, 2> LockinModel::first_order_regressors(double vertex_phase_rad, double curvature_rad_per_s2,
                                                          bool phase_minimum) {
  const double scale = std::sqrt(kTwoPi / curvature_rad_per_s2);
  const double arg = vertex_phase_rad + (phase_minimum ? kPi / 4.0 : -kPi / 4.0);
  return {scale * std::sin(arg), scale * std::cos(arg)};
}

LockinRegressors LockinModel::regressors(double vertex_phase_rad, double curvature_rad_per_s2,
                                         bool phase_minimum) const {
  LockinRegressors x(2 * shape_.harmonics);
  // sin and cos of n·ψ_v ± π/4 from one sincos of ψ_v: the angle-addition recurrence for n·ψ_v,
  // then the quarter turn's rotation ((s ± c)/√2, (c ∓ s)/√2).
  const double s1 = std::sin(vertex_phase_rad);
  const double c1 = std::cos(vertex_phase_rad);
  double sn = s1;
  double cn = c1;
  for (int n = 1; n <= shape_.harmonics; ++n) {
    if (n > 1) {
      const double s_next = sn * c1 + cn * s1;
      cn = cn * c1 - sn * s1;
      sn = s_next;
    }
    // Harmonic n passes the vertex n times faster in phase: curvature n·a (methods.md §2).
    const double scale = std::sqrt(kTwoPi / (static_cast<double>(n) * curvature_rad_per_s2)) / std::numbers::sqrt2;
    x(2 * (n - 1)) = scale * (phase_minimum ? sn + cn : sn - cn);
    x(2 * (n - 1) + 1) = scale * (phase_minimum ? cn - sn : cn + sn);
  }
  return x;
}

void LockinModel::update(const LockinRegressors& x, double measured_step_rad) {
  constexpr double kScoreDecay = 1.0 - 1.0 / kScoreMemory_turnarounds;
  for (std::size_t i = 0; i < filters_.size(); ++i) {
    // Scored before it learns this turnaround: out of sample, as its prediction is used.
    std::visit(
        [&](auto& f) {
          const double r = measured_step_rad - f.predict(x);
          score_[i] = kScoreDecay * score_[i] + (1.0 - kScoreDecay) * r * r;
          f.update(x, measured_step_rad);
        },
        filters_[i]);
  }
  ++samples_;
  if (filters_.size() > 1 && samples_ >= kScoreWarmup_turnarounds) {
    // √(2π/a) of this turnaround: the norm of its first-order regressors.
    const double zone_s = std::hypot(x(0), x(1));
    double best_score = std::numeric_limits<double>::infinity();
    // Whether a filter's harmonics are resolved is asked only of one that would win (its θ is
    // formed for it, a trend filter's moved on to the next turnaround), and never of a
    // first-order filter.
    const auto resolved = [&](const auto& f) {
      if constexpr (std::decay_t<decltype(f)>::kUnknowns == 2) {
        return true;
      } else {
        return harmonics_resolved(f.theta(), zone_s);
      }
    };
    for (std::size_t i = 0; i < filters_.size(); ++i) {
      const double penalised = score_[i] * (1.0 + kComplexityMargin * complexity_[i]);
      if (penalised < best_score && std::visit(resolved, filters_[i])) {
        best_score = penalised;
        best_ = i;
      }
    }
  }
}

bool LockinModel::harmonics_resolved(const LockinRegressors& theta, double zone_s) {
  if (theta.size() <= 2) return true;
  const double step_amplitude = std::hypot(theta(0), theta(1)) * zone_s;
  const double floor_rad = kHarmonicFloor * step_amplitude * step_amplitude / kTwoPi;
  for (Eigen::Index n = 2; 2 * n <= theta.size(); ++n) {
    // Harmonic n's regressors carry √(2π/(n·a)).
    const double amplitude = std::hypot(theta(2 * n - 2), theta(2 * n - 1)) * zone_s / std::sqrt(static_cast<double>(n));
    if (amplitude > floor_rad) return true;
  }
  return false;
}

void LockinModel::warm_start(double lockin_rad_per_s, double beta_rad, double weight_turnarounds,
                             double curvature_rad_per_s2) {
  // θ₁ = −2πK·Ω_L·(cos β, sin β); harmonic n's regressors have E[x·xᵀ] = (π/(n·a))·I over a
  // uniform vertex phase, so W turnarounds carry W·π/(n·a) of information on each.
  const int unknowns = 2 * shape_.harmonics;
  LockinRegressors theta = LockinRegressors::Zero(unknowns);
  theta(0) = -kTwoPi * k_ * lockin_rad_per_s * std::cos(beta_rad);
  theta(1) = -kTwoPi * k_ * lockin_rad_per_s * std::sin(beta_rad);
  LockinRegressors info(unknowns);
  for (int i = 0; i < unknowns; ++i) {
    const auto order = static_cast<double>(i / 2 + 1);
    info(i) = weight_turnarounds * kPi / (order * curvature_rad_per_s2);
  }
  for (AnyFilter& any : filters_) {
    std::visit(
        [&](auto& f) {
          // Each filter weighs the prior as its own memory's worth of turnarounds at most.
          const double scale = std::min(1.0, f.memory_turnarounds() / std::max(weight_turnarounds, 1.0));
          f.warm_start(theta, info * scale);
        },
        any);
  }
  prior_turnarounds_ = static_cast<std::uint64_t>(std::max(weight_turnarounds, 1.0));
}

double LockinModel::lockin_rad_per_s() const {
  const LockinRegressors t = std::visit([](const auto& f) { return f.theta(); }, best());
  return std::hypot(t(0), t(1)) / (kTwoPi * k_);
}

double LockinModel::beta_rad() const {
  const LockinRegressors t = std::visit([](const auto& f) { return f.theta(); }, best());
  return std::atan2(-t(1), -t(0));
}

double LockinModel::harmonic_relative(int n) const {
  const LockinRegressors t = std::visit([](const auto& f) { return f.theta(); }, best());
  if (n < 2 || 2 * n > t.size()) return 0.0;
  const double fundamental = std::hypot(t(0), t(1));
  const auto i = static_cast<Eigen::Index>(2 * (n - 1));
  return fundamental > 0.0 ? std::hypot(t(i), t(i + 1)) / fundamental : 0.0;
}

}  // namespace rlgc
