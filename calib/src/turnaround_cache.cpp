// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/calib/turnaround_cache.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace rlgc::calib {

void GyroCapture::add(const TurnaroundWindow& w, std::uint32_t reversals, std::uint64_t segment) {
  if (!(clock_hz > 0.0)) throw std::invalid_argument("a capture needs the card's clock");
  CachedTurnaround t;
  t.t_ref_s = w.t_ref_s;
  t.phase_ref_rad = w.phase_ref_rad;
  t.first = crossing_ticks.size();
  t.n_before = static_cast<std::uint32_t>(w.before.size());
  t.n_after = static_cast<std::uint32_t>(w.after.size());
  t.reversals = reversals;
  t.segment = segment;
  const Crossing& anchor = w.after.empty() ? w.before.back() : w.after.front();
  t.base_tick = static_cast<std::uint64_t>(std::llround(anchor.time_s * clock_hz));
  t.base_level = anchor.level;
  auto keep = [&](const Crossing& c) {
    const auto tick = static_cast<std::int64_t>(std::llround(c.time_s * clock_hz));
    const std::int64_t dt = tick - static_cast<std::int64_t>(t.base_tick);
    const std::int64_t dl = c.level - t.base_level;
    if (dt < std::numeric_limits<std::int32_t>::min() || dt > std::numeric_limits<std::int32_t>::max() ||
        dl < std::numeric_limits<std::int16_t>::min() || dl > std::numeric_limits<std::int16_t>::max()) {
      throw std::invalid_argument("a turnaround's crossings span more ticks or levels than a capture keeps");
    }
    crossing_ticks.push_back(static_cast<std::int32_t>(dt));
    crossing_levels.push_back(static_cast<std::int16_t>(dl));
  };
  for (const Crossing& c : w.before) keep(c);
  for (const Crossing& c : w.after) keep(c);
  if (phase_step_rad == 0.0) phase_step_rad = w.phase_step_rad;
  t.dither_omega_rad_per_s = w.dither_omega_rad_per_s;
  t.quadrature_error_rad = w.quadrature_error_rad;
  turns.push_back(t);
}

TurnaroundWindow GyroCapture::window(std::size_t i, std::vector<Crossing>& buffer) const {
  const CachedTurnaround& t = turns[i];
  // The very times the compensator had: tick · (1/clock), as Compensator::process computes.
  const double inv_rate = 1.0 / clock_hz;
  const std::size_t n = t.n_before + t.n_after;
  buffer.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint64_t tick = t.base_tick + static_cast<std::uint64_t>(static_cast<std::int64_t>(crossing_ticks[t.first + k]));
    buffer[k] = Crossing{static_cast<double>(tick) * inv_rate, t.base_level + crossing_levels[t.first + k]};
  }
  TurnaroundWindow w;
  w.t_ref_s = t.t_ref_s;
  w.phase_ref_rad = t.phase_ref_rad;
  w.phase_step_rad = phase_step_rad;
  w.dither_omega_rad_per_s = t.dither_omega_rad_per_s;
  w.quadrature_error_rad = t.quadrature_error_rad;
  w.before = std::span<const Crossing>(buffer.data(), t.n_before);
  w.after = std::span<const Crossing>(buffer.data() + t.n_before, t.n_after);
  return w;
}

TimeRange GyroCapture::extent() const {
  double lo = 0.0;
  double hi = 0.0;
  bool any = false;
  auto take = [&](double t) {
    lo = any ? std::min(lo, t) : t;
    hi = any ? std::max(hi, t) : t;
    any = true;
  };
  if (!angles.empty()) {
    take(angles.front().time_s);
    take(angles.back().time_s);
  }
  if (!turns.empty()) {
    take(turns.front().t_ref_s);
    take(turns.back().t_ref_s);
  }
  return TimeRange{lo, std::nextafter(hi, hi + 1.0)};
}

double GyroCapture::angle_rate_hz() const {
  if (angles.size() < 2) return 0.0;
  const double span = angles.back().time_s - angles.front().time_s;
  return span > 0.0 ? static_cast<double>(angles.size() - 1) / span : 0.0;
}

}  // namespace rlgc::calib
