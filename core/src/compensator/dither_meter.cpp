// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/core/compensator/dither_meter.hpp"

#include <algorithm>
#include <cmath>

#include "rlgc/core/units.hpp"

namespace rlgc {
namespace {
/// An interval further than this fraction from the nominal half period is not one half
/// cycle (a turnaround lost to a reset or a fit that failed): it is not averaged.
constexpr double kIntervalTolerance = 0.3;
}  // namespace

DitherMeter::DitherMeter(double nominal_freq_hz, double k_fringes_per_rad)
    : nominal_hz_(nominal_freq_hz), k_(k_fringes_per_rad) {}

void DitherMeter::on_turnaround(double time_s, double curvature_rad_per_s2) {
  if (last_time_s_) {
    const double interval = time_s - *last_time_s_;
    recent_s_[all_intervals_ % kRecentIntervals] = interval;
    ++all_intervals_;
    if (is_half_cycle(interval)) {
      interval_sum_s_ += interval;
      ++intervals_;
    }
  }
  last_time_s_ = time_s;
  if (curvature_rad_per_s2 > 0.0) {
    curvature_sum_ += curvature_rad_per_s2;
    ++curvatures_;
  }
}

bool DitherMeter::is_half_cycle(double interval_s) const {
  const double expected = 0.5 / nominal_hz_;
  return std::abs(interval_s - expected) < kIntervalTolerance * expected;
}

std::optional<double> DitherMeter::freq_hz() const {
  if (intervals_ < kMinIntervals) return std::nullopt;
  return 0.5 * static_cast<double>(intervals_) / interval_sum_s_;
}

std::optional<double> DitherMeter::recent_freq_hz() const {
  if (!freq_hz()) return std::nullopt;
  const std::size_t n = std::min<std::uint64_t>(all_intervals_, kRecentIntervals);
  double sum_s = 0.0;
  std::uint64_t matched = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (is_half_cycle(recent_s_[i])) {
      sum_s += recent_s_[i];
      ++matched;
    }
  }
  if (matched < kMinIntervals) return std::nullopt;
  return 0.5 * static_cast<double>(matched) / sum_s;
}

std::optional<double> DitherMeter::off_nominal_freq_hz() const {
  if (freq_hz() || all_intervals_ < kMinIntervals) return std::nullopt;
  // The median: a lost turnaround's double interval or a chattering one's sliver moves it not.
  const std::size_t n = std::min<std::uint64_t>(all_intervals_, kRecentIntervals);
  std::array<double, kRecentIntervals> sorted = recent_s_;
  const auto mid = sorted.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(sorted.begin(), mid, sorted.begin() + static_cast<std::ptrdiff_t>(n));
  if (!(*mid > 0.0)) return std::nullopt;
  return 0.5 / *mid;
}

std::optional<double> DitherMeter::peak_rate_rad_per_s() const {
  const auto f = freq_hz();
  if (!f || curvatures_ == 0) return std::nullopt;
  const double mean_curvature = curvature_sum_ / static_cast<double>(curvatures_);
  return mean_curvature / (kTwoPi * k_ * kTwoPi * *f);
}

}  // namespace rlgc
