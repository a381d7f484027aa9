// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A time series decimated for drawing. Level k (k = 4 … 20) holds buckets of 2^k samples
// with their first, last, minimum and maximum; the samples themselves are kept for a recent
// window only (`raw_window_s`, default all), because at 6400 samples/s per gyro they are what
// makes a long history heavy. A query for n pixel columns takes the coarsest level still
// finer than a column and gives, per column, the first, the minimum and the maximum (in the
// order they occurred) and the last value: at most four points per column, and the extremes
// are exact at every level, so a single-sample spike is never lost at any zoom. Zoomed in
// past the raw window, a bucket of 16 is the finest detail (still with its exact extremes).
// Gaps (a reset, a lost stretch) are kept as breaks: a NaN point.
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
  /// `raw_window_s` > 0: samples older than this behind the newest are kept only in buckets.
  explicit SeriesPyramid(double raw_window_s = 0.0);

  /// In time order. A gap before this sample breaks the line.
  void append(double t, double v, bool gap_before = false);
  /// Drops the samples older than `t` (and every bucket that held one): the bounded history
  /// of a long session.
  void trim_before(double t);

  /// At most four points per column of [t0, t1] split into `columns` columns.
  [[nodiscard]] std::vector<PlotPoint> query(double t0, double t1, std::size_t columns) const;
  /// Every sample in [t0, t1] (gaps as NaN points): what a CSV export of the view writes.
  /// Beyond the raw window, the first/min/max/last of each bucket of 16 instead.
  [[nodiscard]] std::vector<PlotPoint> raw(double t0, double t1) const;

  /// Samples appended and not trimmed (raw or in buckets).
  [[nodiscard]] std::size_t size() const { return static_cast<std::size_t>(end_ - begin_); }
  [[nodiscard]] bool empty() const { return end_ == begin_; }
  [[nodiscard]] double first_t() const;
  [[nodiscard]] double last_t() const { return samples_.empty() ? 0.0 : samples_.back().t; }
  /// Value range of the samples in [t0, t1] (exact, from the pyramid).
  [[nodiscard]] std::pair<double, double> value_range(double t0, double t1) const;
  /// Bytes held (samples, buckets, breaks): what the memory budget of a long session counts.
  [[nodiscard]] std::size_t bytes() const;

  static constexpr std::size_t kFirstLevel = 4;  ///< the finest buckets: 16 samples
  static constexpr std::size_t kLevels = 20;     ///< the coarsest: 2^20 samples

 private:
  struct Sample {
    double t;
    double v;
  };
  struct Bucket {
    double t_first, t_last;
    double v_first, v_last;
    double v_min, t_min;
    double v_max, t_max;
    bool gap;  ///< a break inside or before it
  };
  static Bucket single(const Sample& s, bool gap);
  static Bucket merge(const Bucket& a, const Bucket& b);
  /// Emits a column's points from one aggregated bucket.
  static void emit_points(const Bucket& b, std::vector<PlotPoint>& out);

  [[nodiscard]] bool has_raw(std::uint64_t i) const { return i >= raw_begin_ && i < end_; }
  [[nodiscard]] bool gap_at(std::uint64_t i) const;
  [[nodiscard]] const Bucket* bucket(std::size_t k, std::uint64_t b) const;
  /// Absolute index of the first sample at or after t (`upper`: after t).
  [[nodiscard]] std::uint64_t index_of(double t, bool upper) const;
  /// Calls `f(bucket)` for a cover of [first, last) by the largest aligned units up to
  /// level `top`, in time order; a unit holding a break is split down to where it is.
  template <class F>
  void cover(std::uint64_t first, std::uint64_t last, std::size_t top, F&& f) const;
  template <class F>
  void visit(std::size_t k, std::uint64_t b, F& f) const;

  double raw_window_s_;
  std::deque<Sample> samples_;               // absolute indices [raw_begin_, end_)
  std::deque<std::uint64_t> gaps_;           // absolute indices of samples with a break before them
  std::vector<std::deque<Bucket>> levels_;   // levels_[k - kFirstLevel]: buckets of 2^k samples
  std::vector<std::uint64_t> first_bucket_;  // absolute index of each level's front bucket
  std::uint64_t begin_ = 0;                  // the oldest sample kept (raw or in a bucket)
  std::uint64_t raw_begin_ = 0;
  std::uint64_t end_ = 0;                    // one past the newest
  Bucket open_{};                            // the finest bucket being filled
};

}  // namespace rlgc::gui
