// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/calib/turnaround_cache.hpp"

#include <algorithm>
#include <cmath>

namespace rlgc::calib {

void GyroCapture::add(const TurnaroundWindow& w, std::uint32_t reversals, std::uint64_t segment) {
  CachedTurnaround t;
  t.t_ref_s = w.t_ref_s;
  t.phase_ref_rad = w.phase_ref_rad;
  t.first = crossings.size();
  t.n_before = static_cast<std::uint32_t>(w.before.size());
  t.n_after = static_cast<std::uint32_t>(w.after.size());
  t.reversals = reversals;
  t.segment = segment;
  crossings.insert(crossings.end(), w.before.begin(), w.before.end());
  crossings.insert(crossings.end(), w.after.begin(), w.after.end());
  if (phase_step_rad == 0.0) {
    phase_step_rad = w.phase_step_rad;
    dither_omega_rad_per_s = w.dither_omega_rad_per_s;
  }
  turns.push_back(t);
}

TurnaroundWindow GyroCapture::window(std::size_t i) const {
  const CachedTurnaround& t = turns[i];
  TurnaroundWindow w;
  w.t_ref_s = t.t_ref_s;
  w.phase_ref_rad = t.phase_ref_rad;
  w.phase_step_rad = phase_step_rad;
  w.dither_omega_rad_per_s = dither_omega_rad_per_s;
  w.before = std::span<const Crossing>(crossings.data() + t.first, t.n_before);
  w.after = std::span<const Crossing>(crossings.data() + t.first + t.n_before, t.n_after);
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
