// SPDX-License-Identifier: GPL-3.0-or-later
#include "rlgc/gui/series_pyramid.hpp"

#include <algorithm>
#include <cmath>

namespace rlgc::gui {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::uint64_t kFinest = std::uint64_t{1} << SeriesPyramid::kFirstLevel;
constexpr std::uint64_t unit(std::size_t k) { return std::uint64_t{1} << k; }
}  // namespace

SeriesPyramid::SeriesPyramid(double raw_window_s)
    : raw_window_s_(raw_window_s), levels_(kLevels - kFirstLevel + 1), first_bucket_(kLevels - kFirstLevel + 1, 0) {}

SeriesPyramid::Bucket SeriesPyramid::single(const Sample& s, bool gap) {
  return Bucket{s.t, s.t, s.v, s.v, s.v, s.t, s.v, s.t, gap};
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

bool SeriesPyramid::gap_at(std::uint64_t i) const { return std::binary_search(gaps_.begin(), gaps_.end(), i); }

const SeriesPyramid::Bucket* SeriesPyramid::bucket(std::size_t k, std::uint64_t b) const {
  const std::deque<Bucket>& level = levels_[k - kFirstLevel];
  const std::uint64_t front = first_bucket_[k - kFirstLevel];
  if (level.empty() || b < front || b - front >= level.size()) return nullptr;
  return &level[b - front];
}

void SeriesPyramid::append(double t, double v, bool gap_before) {
  const std::uint64_t i = end_++;
  samples_.push_back(Sample{t, v});
  if (gap_before) gaps_.push_back(i);
  const Bucket s = single(samples_.back(), gap_before);
  open_ = i % kFinest == 0 ? s : merge(open_, s);
  // Sample i completes bucket B = (i+1)/2^k − 1 of level k when i+1 is a multiple of 2^k:
  // the finest from the samples, the others as the merge of buckets 2B, 2B+1 below.
  if ((i + 1) % kFinest == 0 && (i + 1 - kFinest) >= begin_) {
    std::deque<Bucket>& finest = levels_[0];
    if (finest.empty()) first_bucket_[0] = i / kFinest;
    finest.push_back(open_);
    for (std::size_t k = kFirstLevel + 1; k <= kLevels; ++k) {
      if ((i + 1) % unit(k) != 0) break;
      const std::uint64_t b = (i + 1) / unit(k) - 1;
      const std::deque<Bucket>& below = levels_[k - 1 - kFirstLevel];
      if (below.size() < 2 || first_bucket_[k - 1 - kFirstLevel] > 2 * b) break;
      std::deque<Bucket>& level = levels_[k - kFirstLevel];
      if (level.empty()) first_bucket_[k - kFirstLevel] = b;
      level.push_back(merge(below[below.size() - 2], below.back()));
    }
  }
  // Samples behind the raw window live on in their finest bucket only.
  if (raw_window_s_ > 0.0) {
    while (!samples_.empty() && samples_.front().t < t - raw_window_s_ && bucket(kFirstLevel, raw_begin_ / kFinest) != nullptr) {
      samples_.pop_front();
      ++raw_begin_;
    }
  }
}

std::uint64_t SeriesPyramid::index_of(double t, bool upper) const {
  if (!samples_.empty() && t >= samples_.front().t) {
    const auto it = upper ? std::upper_bound(samples_.begin(), samples_.end(), t, [](double x, const Sample& s) { return x < s.t; })
                          : std::lower_bound(samples_.begin(), samples_.end(), t, [](const Sample& s, double x) { return s.t < x; });
    return raw_begin_ + static_cast<std::uint64_t>(it - samples_.begin());
  }
  if (begin_ >= raw_begin_) return begin_;  // nothing older than the raw samples
  // In the stretch kept only as finest buckets: whole buckets.
  const std::deque<Bucket>& finest = levels_[0];
  const auto it = upper ? std::upper_bound(finest.begin(), finest.end(), t, [](double x, const Bucket& b) { return x < b.t_first; })
                        : std::lower_bound(finest.begin(), finest.end(), t, [](const Bucket& b, double x) { return b.t_last < x; });
  const std::uint64_t at = (first_bucket_[0] + static_cast<std::uint64_t>(it - finest.begin())) * kFinest;
  return std::clamp(at, begin_, raw_begin_);
}

void SeriesPyramid::trim_before(double t) {
  const std::uint64_t from = index_of(t, false);
  if (from <= begin_) return;
  begin_ = from;
  while (raw_begin_ < begin_ && !samples_.empty()) {
    samples_.pop_front();
    ++raw_begin_;
  }
  raw_begin_ = std::max(raw_begin_, begin_);
  while (!gaps_.empty() && gaps_.front() < begin_) gaps_.pop_front();
  // Every bucket that held a dropped sample goes too.
  for (std::size_t k = kFirstLevel; k <= kLevels; ++k) {
    std::deque<Bucket>& level = levels_[k - kFirstLevel];
    while (!level.empty() && first_bucket_[k - kFirstLevel] * unit(k) < begin_) {
      level.pop_front();
      ++first_bucket_[k - kFirstLevel];
    }
  }
}

double SeriesPyramid::first_t() const {
  if (empty()) return 0.0;
  if (begin_ < raw_begin_ && !levels_[0].empty()) return levels_[0].front().t_first;
  return samples_.empty() ? 0.0 : samples_.front().t;
}

template <class F>
void SeriesPyramid::visit(std::size_t k, std::uint64_t b, F& f) const {
  const Bucket& B = *bucket(k, b);
  if (!B.gap) {
    f(B);
    return;
  }
  if (k > kFirstLevel) {
    visit(k - 1, 2 * b, f);
    visit(k - 1, 2 * b + 1, f);
    return;
  }
  if (!has_raw(b * kFinest) || !has_raw(b * kFinest + kFinest - 1)) {
    f(B);  // past the raw window: the break lands at the bucket's start
    return;
  }
  for (std::uint64_t i = b * kFinest; i < (b + 1) * kFinest; ++i) f(single(samples_[i - raw_begin_], gap_at(i)));
}

template <class F>
void SeriesPyramid::cover(std::uint64_t first, std::uint64_t last, std::size_t top, F&& f) const {
  std::uint64_t i = first;
  while (i < last) {
    bool taken = false;
    for (std::size_t k = top; k >= kFirstLevel && k <= kLevels; --k) {
      if (i % unit(k) == 0 && i + unit(k) <= last && bucket(k, i / unit(k)) != nullptr) {
        visit(k, i / unit(k), f);
        i += unit(k);
        taken = true;
        break;
      }
    }
    if (taken) continue;
    if (has_raw(i)) {
      f(single(samples_[i - raw_begin_], gap_at(i)));
      ++i;
    } else if (bucket(kFirstLevel, i / kFinest) != nullptr) {  // an edge past the raw window
      visit(kFirstLevel, i / kFinest, f);
      i = (i / kFinest + 1) * kFinest;
    } else {
      ++i;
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
  if (empty() || columns == 0 || !(t1 > t0)) return out;
  const std::uint64_t first = index_of(t0, false);
  const std::uint64_t last = index_of(t1, true);
  if (first >= last) return out;
  const std::uint64_t count = last - first;
  // The coarsest level with at least `columns` buckets across the range (none: samples).
  std::size_t top = kFirstLevel - 1;
  while (top < kLevels && (count >> (top + 1)) >= columns && !levels_[top + 1 - kFirstLevel].empty()) ++top;
  const double width = (t1 - t0) / static_cast<double>(columns);
  std::size_t column = static_cast<std::size_t>(-1);
  Bucket acc{};
  bool open = false;
  cover(first, last, top, [&](const Bucket& b) {
    const auto c = static_cast<std::size_t>(std::clamp((b.t_first - t0) / width, 0.0, static_cast<double>(columns - 1)));
    if (b.gap) {
      // A break before this unit (cover splits a unit down to the sample that has it): close
      // what came before, break the line, start afresh here.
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
  });
  if (open) emit_points(acc, out);
  return out;
}

std::vector<PlotPoint> SeriesPyramid::raw(double t0, double t1) const {
  std::vector<PlotPoint> out;
  if (empty() || t1 < t0) return out;
  const std::uint64_t first = index_of(t0, false);
  const std::uint64_t last = index_of(t1, true);
  cover(first, last, kFirstLevel - 1, [&](const Bucket& b) {
    if (b.gap) out.push_back(PlotPoint{b.t_first, kNaN});
    emit_points(b, out);
  });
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

std::size_t SeriesPyramid::bytes() const {
  std::size_t n = samples_.size() * sizeof(Sample) + gaps_.size() * sizeof(std::uint64_t);
  for (const std::deque<Bucket>& level : levels_) n += level.size() * sizeof(Bucket);
  return n;
}

}  // namespace rlgc::gui
