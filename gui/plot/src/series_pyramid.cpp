// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/gui/series_pyramid.hpp"

#include <algorithm>
#include <cmath>

namespace rlgc::gui {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

SeriesPyramid::SeriesPyramid() : levels_(kLevels), first_bucket_(kLevels, 0) {}

SeriesPyramid::Bucket SeriesPyramid::bucket_of(const Sample& s) {
  return Bucket{s.t, s.t, s.v, s.v, s.v, s.t, s.v, s.t, s.gap_before};
}

SeriesPyramid::Bucket SeriesPyramid::merge(const Bucket& a, const Bucket& b) {
  Bucket m;
  m.t_first = a.t_first;
  m.v_first = a.v_first;
  m.t_last = b.t_last;
  m.v_last = b.v_last;
  if (b.v_min < a.v_min) {
    m.v_min = b.v_min;
    m.t_min = b.t_min;
  } else {
    m.v_min = a.v_min;
    m.t_min = a.t_min;
  }
  if (b.v_max > a.v_max) {
    m.v_max = b.v_max;
    m.t_max = b.t_max;
  } else {
    m.v_max = a.v_max;
    m.t_max = a.t_max;
  }
  m.gap = a.gap || b.gap;
  return m;
}

void SeriesPyramid::append(double t, double v, bool gap_before) {
  samples_.push_back(Sample{t, v, gap_before});
  // Sample n (counted from the very first) completes bucket B = n/2^k − 1 of level k when n
  // is a multiple of 2^k: the merge of buckets 2B and 2B+1 of level k−1 (samples at k = 1).
  const std::uint64_t n = offset_ + samples_.size();
  Bucket right = bucket_of(samples_.back());
  for (std::size_t k = 1; k <= kLevels; ++k) {
    const std::uint64_t size = std::uint64_t{1} << k;
    if (n % size != 0) break;
    const std::uint64_t b = n / size - 1;
    Bucket left;
    if (k == 1) {
      if (samples_.size() < 2) break;  // its other half was trimmed away
      left = bucket_of(samples_[samples_.size() - 2]);
    } else {
      const std::deque<Bucket>& below = levels_[k - 2];
      if (below.size() < 2 || first_bucket_[k - 2] > 2 * b) break;
      left = below[below.size() - 2];
    }
    right = merge(left, right);
    std::deque<Bucket>& level = levels_[k - 1];
    if (level.empty()) first_bucket_[k - 1] = b;
    level.push_back(right);
  }
}

void SeriesPyramid::trim_before(double t) {
  std::uint64_t drop = 0;
  while (drop < samples_.size() && samples_[drop].t < t) ++drop;
  if (drop == 0) return;
  samples_.erase(samples_.begin(), samples_.begin() + static_cast<std::ptrdiff_t>(drop));
  offset_ += drop;
  // Every bucket that held a dropped sample goes too.
  for (std::size_t k = 1; k <= kLevels; ++k) {
    std::deque<Bucket>& level = levels_[k - 1];
    const std::uint64_t size = std::uint64_t{1} << k;
    while (!level.empty() && first_bucket_[k - 1] * size < offset_) {
      level.pop_front();
      ++first_bucket_[k - 1];
    }
  }
}

void SeriesPyramid::emit_points(const Bucket& b, std::vector<PlotPoint>& out) {
  out.push_back(PlotPoint{b.t_first, b.v_first});
  if (b.t_min < b.t_max) {
    if (b.t_min > b.t_first) out.push_back(PlotPoint{b.t_min, b.v_min});
    if (b.t_max > b.t_min && b.t_max < b.t_last) out.push_back(PlotPoint{b.t_max, b.v_max});
  } else {
    if (b.t_max > b.t_first) out.push_back(PlotPoint{b.t_max, b.v_max});
    if (b.t_min > b.t_max && b.t_min < b.t_last) out.push_back(PlotPoint{b.t_min, b.v_min});
  }
  if (b.t_last > b.t_first) out.push_back(PlotPoint{b.t_last, b.v_last});
}

std::vector<PlotPoint> SeriesPyramid::query(double t0, double t1, std::size_t columns) const {
  std::vector<PlotPoint> out;
  if (samples_.empty() || columns == 0 || !(t1 > t0)) return out;
  const auto lo = std::lower_bound(samples_.begin(), samples_.end(), t0, [](const Sample& s, double t) { return s.t < t; });
  const auto hi = std::upper_bound(samples_.begin(), samples_.end(), t1, [](double t, const Sample& s) { return t < s.t; });
  const auto first = static_cast<std::uint64_t>(lo - samples_.begin());
  const auto last = static_cast<std::uint64_t>(hi - samples_.begin());  // one past
  if (first >= last) return out;
  const std::uint64_t count = last - first;
  // The coarsest level with at least `columns` buckets across the range.
  std::size_t level = 0;
  while (level < kLevels && (count >> (level + 1)) >= columns && !levels_[level].empty()) ++level;
  const double width = (t1 - t0) / static_cast<double>(columns);
  const std::uint64_t size = std::uint64_t{1} << level;
  std::size_t column = static_cast<std::size_t>(-1);
  Bucket acc{};
  bool open = false;
  auto add = [&](const Bucket& b) {
    const auto c = static_cast<std::size_t>(std::clamp((b.t_first - t0) / width, 0.0, static_cast<double>(columns - 1)));
    if (b.gap) {
      // A single sample with a break before it (add_bucket splits every bucket that holds
      // one): close what came before, break the line, start afresh at this sample.
      if (open) emit_points(acc, out);
      out.push_back(PlotPoint{b.t_first, kNaN});
      acc = b;
      acc.gap = false;
      column = c;
      open = true;
      return;
    }
    if (open && c == column) {
      acc = merge(acc, b);
      return;
    }
    if (open) emit_points(acc, out);
    acc = b;
    column = c;
    open = true;
  };
  // A bucket holding a break is split down to its samples so the break lands exactly where
  // it is and the stretches either side are never joined; breaks are rare, so this is cheap.
  auto add_bucket = [&](auto&& self, std::size_t k, std::uint64_t index) -> void {
    if (k == 0) {
      add(bucket_of(samples_[index - offset_]));
      return;
    }
    const Bucket& b = levels_[k - 1][index - first_bucket_[k - 1]];
    if (!b.gap) {
      add(b);
      return;
    }
    self(self, k - 1, 2 * index);
    self(self, k - 1, 2 * index + 1);
  };
  // Samples before the first whole bucket, the whole buckets, then the samples after them.
  const std::uint64_t abs_first = offset_ + first;
  const std::uint64_t abs_last = offset_ + last;
  std::uint64_t b0 = 0;
  std::uint64_t b1 = 0;
  if (level > 0) {
    const std::deque<Bucket>& buckets = levels_[level - 1];
    b0 = std::max((abs_first + size - 1) / size, first_bucket_[level - 1]);
    b1 = std::min(abs_last / size, first_bucket_[level - 1] + buckets.size());
  }
  if (level == 0 || b0 >= b1) {
    for (std::uint64_t i = first; i < last; ++i) add(bucket_of(samples_[i]));
  } else {
    for (std::uint64_t i = first; i < b0 * size - offset_; ++i) add(bucket_of(samples_[i]));
    for (std::uint64_t b = b0; b < b1; ++b) add_bucket(add_bucket, level, b);
    for (std::uint64_t i = b1 * size - offset_; i < last; ++i) add(bucket_of(samples_[i]));
  }
  if (open) emit_points(acc, out);
  return out;
}

std::vector<PlotPoint> SeriesPyramid::raw(double t0, double t1) const {
  std::vector<PlotPoint> out;
  for (const Sample& s : samples_) {
    if (s.t < t0 || s.t > t1) continue;
    if (s.gap_before) out.push_back(PlotPoint{s.t, kNaN});
    out.push_back(PlotPoint{s.t, s.v});
  }
  return out;
}

std::pair<double, double> SeriesPyramid::value_range(double t0, double t1) const {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (const PlotPoint& p : query(t0, t1, 1024)) {
    if (std::isnan(p.v)) continue;
    lo = std::min(lo, p.v);
    hi = std::max(hi, p.v);
  }
  return {lo, hi};
}

}  // namespace rlgc::gui
