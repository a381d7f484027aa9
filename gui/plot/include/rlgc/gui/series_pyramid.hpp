// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A time series decimated for drawing. Level 0 holds every sample; level k holds buckets of
// 2^k samples with their first, last, minimum and maximum. A query for n pixel columns takes
// the coarsest level still finer than a column and gives, per column, the first, the minimum
// and the maximum (in the order they occurred) and the last value: at most four points per
// column, and the extremes are exact at every level, so a single-sample spike is never lost
// at any zoom. Gaps (a reset, a lost stretch) are kept as breaks: a NaN point.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <vector>

namespace rlgc::gui {

struct PlotPoint {
  double t = 0.0;
  double v = 0.0;  ///< NaN: the line breaks here
  friend bool operator==(const PlotPoint&, const PlotPoint&) = default;
};

class SeriesPyramid {
 public:
  SeriesPyramid();

  /// In time order. A gap before this sample breaks the line.
  void append(double t, double v, bool gap_before = false);
  /// Drops the samples older than `t` (and every bucket that held one): the bounded history
  /// of a long session.
  void trim_before(double t);

  /// At most four points per column of [t0, t1] split into `columns` columns.
  [[nodiscard]] std::vector<PlotPoint> query(double t0, double t1, std::size_t columns) const;
  /// Every sample in [t0, t1] (gaps as NaN points): what a CSV export of the view writes.
  [[nodiscard]] std::vector<PlotPoint> raw(double t0, double t1) const;

  [[nodiscard]] std::size_t size() const { return samples_.size(); }
  [[nodiscard]] bool empty() const { return samples_.empty(); }
  [[nodiscard]] double first_t() const { return samples_.empty() ? 0.0 : samples_.front().t; }
  [[nodiscard]] double last_t() const { return samples_.empty() ? 0.0 : samples_.back().t; }
  /// Value range of the samples in [t0, t1] (exact, from the pyramid).
  [[nodiscard]] std::pair<double, double> value_range(double t0, double t1) const;

  static constexpr std::size_t kLevels = 20;  ///< buckets up to 2^20 samples

 private:
  struct Sample {
    double t;
    double v;
    bool gap_before;
  };
  struct Bucket {
    double t_first, t_last;
    double v_first, v_last;
    double v_min, t_min;
    double v_max, t_max;
    bool gap;  ///< a break inside or before it
  };
  static Bucket bucket_of(const Sample& s);
  static Bucket merge(const Bucket& a, const Bucket& b);
  /// Emits a column's points from one aggregated bucket.
  static void emit_points(const Bucket& b, std::vector<PlotPoint>& out);

  std::deque<Sample> samples_;
  std::vector<std::deque<Bucket>> levels_;  // levels_[k-1]: buckets of 2^k samples
  std::vector<std::uint64_t> first_bucket_;  // absolute index of each level's front bucket
  std::uint64_t offset_ = 0;                 // samples dropped from the front
};

}  // namespace rlgc::gui
