// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// What the GUI shows of a running session, as plain data (no Qt): per gyro the dither-free
// angle (uncompensated and compensated) and, for a simulated source, its error against the
// truth as decimating pyramids; the turnaround steps and the learned constants over time;
// estimated against true steps; and the angle samples the Allan worker has not yet had. Fed
// on the GUI thread from the session observer's inbox; bounded by the history it is given.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <span>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rlgc/gui/series_pyramid.hpp"
#include "rlgc/session/session_observer.hpp"

namespace rlgc::gui {

/// Raw samples of the plotted series are kept for this long behind the newest; older ones
/// live on in buckets of 16 with their exact extremes (series_pyramid.hpp). A minute covers
/// every zoom a bench engineer uses on what just happened, at a tenth of the memory.
inline constexpr double kRawWindow_s = 60.0;

struct GyroSeries {
  std::string serial;
  double k_fringes_per_rad = 0.0;
  double dither_freq_hz = 0.0;
  SeriesPyramid angle_uncompensated_deg{kRawWindow_s};  ///< angle turned since the first sample
  SeriesPyramid angle_compensated_deg{kRawWindow_s};
  SeriesPyramid error_uncompensated_arcsec{kRawWindow_s};  ///< against the truth (simulated sources only)
  SeriesPyramid error_compensated_arcsec{kRawWindow_s};
  SeriesPyramid step_applied_rad{kRawWindow_s};  ///< per turnaround
  SeriesPyramid lockin_deg_per_s{kRawWindow_s};  ///< learned, per snapshot
  SeriesPyramid beta_rad{kRawWindow_s};
  /// (true, applied) steps of matched turnarounds (simulated sources), the latest ones.
  std::deque<std::pair<double, double>> step_pairs;
  /// Dither-free angle samples not yet handed to the Allan worker, which keeps the whole
  /// session's Allan sums itself (take_fresh_angles): nothing here grows with the session.
  std::vector<AngleSample> fresh_angles;
  std::uint64_t angle_count = 0;
  double learning_end_s = 0.0;  ///< the last learning turnaround (the Allan curves start after it)
  bool has_truth = false;

  // Running state.
  std::optional<AngleSample> first;
  double error_unc_rad = 0.0;
  double error_comp_rad = 0.0;
  std::deque<TurnaroundRecord> pending_records;
  std::deque<TurnaroundTruth> pending_truth;
};

class LiveModel {
 public:
  /// `history_s` > 0 bounds what is kept (0: the whole session); `pairs` bounds step_pairs.
  explicit LiveModel(double history_s = 0.0, std::size_t pairs = 5000);

  void start(const session::SessionStart& start);
  void add(std::span<const TurnaroundRecord> turns, std::span<const AngleSample> angles);
  void add_truth(std::span<const TurnaroundTruth> truth);
  void add_snapshot(const session::SessionSnapshot& snapshot);

  [[nodiscard]] const std::vector<GyroSeries>& gyros() const { return gyros_; }
  /// Gyro g's angle samples since the last call (for the Allan worker).
  [[nodiscard]] std::vector<AngleSample> take_fresh_angles(std::size_t g) { return std::exchange(gyros_[g].fresh_angles, {}); }
  [[nodiscard]] const std::optional<session::SessionSnapshot>& snapshot() const { return snapshot_; }
  [[nodiscard]] const std::optional<session::SessionStart>& started() const { return start_; }
  /// Card time of the newest sample (0 before any).
  [[nodiscard]] double last_t() const { return last_t_; }
  [[nodiscard]] double first_t() const;
  /// Bytes the plotted series and the Allan worker's angle samples hold: the GUI's own share
  /// of a long session's memory (the session's result store is the other).
  [[nodiscard]] std::size_t bytes() const;

 private:
  void match(GyroSeries& g, bool flush);
  void trim();

  double history_s_;
  std::size_t max_pairs_;
  std::vector<GyroSeries> gyros_;
  std::optional<session::SessionSnapshot> snapshot_;
  std::optional<session::SessionStart> start_;
  double last_t_ = 0.0;
};

}  // namespace rlgc::gui
