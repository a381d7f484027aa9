// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/pickoff_smoother.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "rlgc/core/compensator/quadratic_moments.hpp"

namespace rlgc {

namespace {
/// The nearest whole number (a truncating conversion: std::round is a libm call here, and
/// this runs for every pick-off crossing and its neighbours).
std::int64_t nearest(double x) { return static_cast<std::int64_t>(x + (x >= 0.0 ? 0.5 : -0.5)); }
}  // namespace

PickoffSmoother::PickoffSmoother(const PickoffSmoothing& settings) : settings_(settings) {
  if (settings_.half_width_periods > PickoffSmoothing::kMaxHalfWidth_periods) {
    throw std::invalid_argument("pick-off fit: at most " + std::to_string(PickoffSmoothing::kMaxHalfWidth_periods) +
                                " periods on each side (got " + std::to_string(settings_.half_width_periods) + ")");
  }
}

void PickoffSmoother::push(const AngleSample& sample, double beat_rate_rad_per_s, double dither_freq_hz,
                           std::vector<AngleSample>& out) {
  if (settings_.half_width_periods <= 0 || !(dither_freq_hz > 0.0)) {
    out.push_back(sample);
    return;
  }
  period_s_ = 1.0 / dither_freq_hz;
  // Half periods counted from one crossing to the next, not from a distant one: a step of
  // one half period rounds right even while the frequency is still the nominal one and
  // percent off (the measured one comes after 64 turnarounds).
  const std::int64_t halves =
      held_.empty() ? 0 : held_.back().halves + nearest((sample.time_s - held_.back().sample.time_s) * 2.0 / period_s_);
  held_.push_back(Held{sample, beat_rate_rad_per_s, halves});
  const std::int64_t span = span_halves();
  // The oldest unemitted sample is ready once a crossing beyond its span has come.
  while (next_ < held_.size() && held_.back().halves > held_[next_].halves + span) emit_front(out);
}

void PickoffSmoother::flush(std::vector<AngleSample>& out) {
  while (next_ < held_.size()) emit_front(out);
  held_.clear();
  next_ = 0;
}

void PickoffSmoother::learn_walk(std::span<const FitPoint> points, const Eigen::Vector3d& coef) {
  // The fit's residuals in period order, and their products with the previous one's.
  double lag_sum = 0.0;
  double square_sum = 0.0;
  double previous = 0.0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    const double n = points[k].n;
    const double r = points[k].y - (coef(0) + n * (coef(1) + n * coef(2)));
    if (k > 0) lag_sum += r * previous;
    square_sum += r * r;
    previous = r;
  }
  constexpr double kDecay = 1.0 - 1.0 / kWalkMemory_fits;
  lag_sum_s2_ = kDecay * lag_sum_s2_ + lag_sum;
  square_sum_s2_ = kDecay * square_sum_s2_ + square_sum;
  ++walk_fits_;
}

bool PickoffSmoother::rounding_walks() const {
  // Until the pooled correlation has fits enough to tell, the fitted times are used.
  if (walk_fits_ < kWalkWarmup_fits) return true;
  return square_sum_s2_ > 0.0 && lag_sum_s2_ / square_sum_s2_ > kMinWalkCorrelation;
}

void PickoffSmoother::emit_front(std::vector<AngleSample>& out) {
  const Held& c = held_[next_];
  const double t_c = c.sample.time_s;
  const std::int64_t span = span_halves();
  // Quadratic in the period number n, fitted to the same direction's stamped times less the
  // centre's and n periods: what is left is microseconds of detuning and picoseconds to
  // nanoseconds of rounding, so the residual from the normal equations (yᵀy − cᵀAᵀy) is not
  // lost to cancellation even for a picosecond tagger. Moments summed as scalars.
  QuadraticMoments moments;
  double yy = 0.0;
  int points = 0;
  // The same points again for the residuals' correlation (learn_walk), in period order.
  std::array<FitPoint, kMaxFitPoints> fit_points;
  for (const Held& h : held_) {
    const std::int64_t halves = h.halves - c.halves;
    // An odd number of half periods away is the other direction.
    if (halves % 2 != 0 || halves < -span || halves > span) continue;
    const auto n = static_cast<double>(halves / 2);
    const double y = (h.sample.time_s - t_c) - n * period_s_;
    moments.add(n, y);
    yy += y * y;
    fit_points[static_cast<std::size_t>(points)] = FitPoint{n, y};
    ++points;
  }
  AngleSample s = c.sample;
  bool kept = true;
  if (points >= kMinPoints) {
    const std::optional<Eigen::Vector3d> solved = moments.solve();
    const Eigen::Vector3d coef = solved.value_or(Eigen::Vector3d::Zero());
    const Eigen::Vector3d aty = moments.right_side();
    const double rss = std::max(0.0, yy - coef.dot(aty));
    const double residual_var_s2 = rss / (points - 3);
    const double rounding_var_s2 = settings_.tick_s * settings_.tick_s / 12.0;
    const double limit = kMaxResidualToRounding * kMaxResidualToRounding * rounding_var_s2;
    const bool fits = solved.has_value() && rounding_var_s2 > 0.0 && residual_var_s2 <= limit;
    if (fits) learn_walk(std::span<const FitPoint>(fit_points.data(), static_cast<std::size_t>(points)), coef);
    if (fits && rounding_walks()) {
      const double shift_s = coef(0);
      s.time_s = t_c + shift_s;
      s.uncompensated_rad += c.beat_rate_rad_per_s * shift_s;
      s.compensated_rad += c.beat_rate_rad_per_s * shift_s;
      kept = false;
    }
  }
  ++(kept ? kept_raw_ : smoothed_);
  out.push_back(s);
  ++next_;
  // Neighbours older than the next centre's span are not needed again.
  if (next_ < held_.size()) {
    const std::int64_t oldest_needed = held_[next_].halves - span;
    while (next_ > 0 && held_.front().halves < oldest_needed) {
      held_.pop_front();
      --next_;
    }
  }
}

}  // namespace rlgc
