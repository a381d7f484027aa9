// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/pickoff_smoother.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace rlgc {

namespace {
/// Crossings of one direction are a period apart; a neighbour belongs to the span if within
/// this many periods beyond the half width (its period number rounds to the half width).
constexpr double kSpanSlack_periods = 0.5;
}  // namespace

void PickoffSmoother::push(const AngleSample& sample, double beat_rate_rad_per_s, Edge direction,
                           double dither_freq_hz, std::vector<AngleSample>& out) {
  if (settings_.half_width_periods <= 0 || !(dither_freq_hz > 0.0)) {
    out.push_back(sample);
    return;
  }
  period_s_ = 1.0 / dither_freq_hz;
  held_.push_back(Held{sample, beat_rate_rad_per_s, direction});
  const double span_s = (settings_.half_width_periods + kSpanSlack_periods) * period_s_;
  // The oldest unemitted sample is ready once a crossing beyond its span has come.
  while (next_ < held_.size() && held_.back().sample.time_s > held_[next_].sample.time_s + span_s) emit_front(out);
}

void PickoffSmoother::flush(std::vector<AngleSample>& out) {
  while (next_ < held_.size()) emit_front(out);
  held_.clear();
  next_ = 0;
}

void PickoffSmoother::emit_front(std::vector<AngleSample>& out) {
  const Held& c = held_[next_];
  const double t_c = c.sample.time_s;
  const double span_s = (settings_.half_width_periods + kSpanSlack_periods) * period_s_;
  // Quadratic in the period number n, fitted to the same direction's stamped times less the
  // centre's and n periods: what is left is microseconds of detuning and picoseconds to
  // nanoseconds of rounding, so the residual from the normal equations (yᵀy − cᵀAᵀy) is not
  // lost to cancellation even for a picosecond tagger. Moments summed as scalars: this runs
  // for every pick-off crossing.
  const double per_period = 1.0 / period_s_;
  double sn[5] = {0.0, 0.0, 0.0, 0.0, 0.0};  // Σnᵏ
  double sy[3] = {0.0, 0.0, 0.0};            // Σnᵏ·y
  double yy = 0.0;
  int points = 0;
  for (const Held& h : held_) {
    const double dt = h.sample.time_s - t_c;
    if (h.direction != c.direction || std::abs(dt) > span_s) continue;
    // The nearest whole period (a truncating conversion: std::round is a libm call here).
    const double x = dt * per_period;
    const double n = static_cast<double>(static_cast<long>(x + (x >= 0.0 ? 0.5 : -0.5)));
    const double y = dt - n * period_s_;
    const double n2 = n * n;
    sn[0] += 1.0;
    sn[1] += n;
    sn[2] += n2;
    sn[3] += n2 * n;
    sn[4] += n2 * n2;
    sy[0] += y;
    sy[1] += n * y;
    sy[2] += n2 * y;
    yy += y * y;
    ++points;
  }
  Eigen::Matrix3d ata;
  ata << sn[0], sn[1], sn[2], sn[1], sn[2], sn[3], sn[2], sn[3], sn[4];
  const Eigen::Vector3d aty(sy[0], sy[1], sy[2]);
  AngleSample s = c.sample;
  bool kept = true;
  if (points >= kMinPoints) {
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(ata);
    const Eigen::Vector3d coef = ldlt.solve(aty);
    // Residual sum of squares from the normal equations: yᵀy − cᵀAᵀy.
    const double rss = std::max(0.0, yy - coef.dot(aty));
    const double residual_var_s2 = rss / (points - 3);
    const double rounding_var_s2 = settings_.tick_s * settings_.tick_s / 12.0;
    const double limit = kMaxResidualToRounding * kMaxResidualToRounding * rounding_var_s2;
    if (ldlt.info() == Eigen::Success && rounding_var_s2 > 0.0 && residual_var_s2 <= limit) {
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
    const double oldest_needed_s = held_[next_].sample.time_s - span_s;
    while (next_ > 0 && held_.front().sample.time_s < oldest_needed_s) {
      held_.pop_front();
      --next_;
    }
  }
}

}  // namespace rlgc
